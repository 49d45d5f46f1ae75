//! Integration tests of the planning core, one binary, modules by theme.

mod motion;
