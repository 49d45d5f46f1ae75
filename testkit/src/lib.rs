//! Test kit of the armplan workspace (not published).
//!
//! - [`oracle`]: an independent dense re-check of returned paths. It reads the scene and
//!   the path as wire JSON and shares no code with `armplan-core`: its own forward
//!   kinematics (written from the DH conventions), its own point/segment distances to
//!   every obstacle type, and a dense interpolation of every segment.
//! - [`urdf`]: the oracle's own URDF/SRDF reader, chain selection, forward kinematics,
//!   self-collision pairs and shape distances (the `panda` and `ur5` presets embed
//!   `robots/`).
//! - [`fixtures`]: the paper's arm, scene and query, and the UR5 table, as wire JSON.
//! - [`rng`]: a tiny seeded generator (splitmix64) for reproducible scenes and queries.
//! - [`http`]: a minimal HTTP/1.1 client (keep-alive or one request per connection) for
//!   tests and tools that talk to a real `armplan serve`.

pub mod fixtures;
pub mod http;
pub mod oracle;
pub mod rng;
pub mod urdf;
