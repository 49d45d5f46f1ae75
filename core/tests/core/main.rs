//! Integration tests of the planning core, one binary, modules by theme.

mod motion;
mod oracle;
mod planner;
mod roadmap;
