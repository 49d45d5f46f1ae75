//! Integration tests of the planning core, one binary, modules by theme.

mod arm;
mod delaunay;
mod layers;
mod motion;
mod planner;
mod regression;
mod roadmap;
mod support;
mod urdf;
