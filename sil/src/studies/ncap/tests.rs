//! Tests of the grid, its cases and its scoring.

use super::*;
