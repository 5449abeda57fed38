//! CAN database codec (under construction).
#![cfg_attr(not(test), no_std)]
