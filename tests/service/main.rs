//! Black-box tests of the armplan service: requests through the router (`oneshot`, no
//! socket) and a few over a real socket. Modules by theme.

mod common;

mod builds;
mod cache;
mod contract;
mod definition;
mod edge;
mod errors;
mod examples;
mod faults;
mod fuzz;
mod hash;
mod lifecycle;
mod limits;
mod patch;
mod regression;
mod robot_model;
mod routes;
mod trajectory;
mod urdf;
