//! Software-in-the-loop harness (under construction).
