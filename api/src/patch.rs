//! Scene patches: the body of `PATCH /v1/scenes/{scene_id}`, a JSON Patch (RFC 6902).
//!
//! A patch is a list of operations applied in order to the scene's definition as
//! `GET /v1/scenes/{scene_id}` answers it (its `scene` member); the result is a new scene,
//! prepared like a `POST /v1/scenes` of it. Paths are JSON Pointers (RFC 6901, `~0` for
//! `~`, `~1` for `/`). One extension: where a pointer meets an array, a token that is
//! not an index (digits) or `-` names the element whose `name` member equals it, so
//! `/obstacles/fixture/center` is the centre of the obstacle named `fixture`
//! (obstacle names never look like indices; see [`crate::Obstacle`]).

use serde::{Deserialize, Serialize};

/// One JSON Patch operation (RFC 6902 section 4).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(tag = "op", rename_all = "snake_case", deny_unknown_fields)]
pub enum PatchOp {
    /// `{"op": "add", "path", "value"}`: sets an object member, or inserts into an
    /// array before the element at `path` (`-`: appends).
    Add {
        /// Where.
        path: String,
        /// What.
        value: serde_json::Value,
    },
    /// `{"op": "remove", "path"}`: removes the member or element at `path` (it must
    /// exist).
    Remove {
        /// Where.
        path: String,
    },
    /// `{"op": "replace", "path", "value"}`: replaces the value at `path` (it must exist).
    Replace {
        /// Where.
        path: String,
        /// The new value.
        value: serde_json::Value,
    },
    /// `{"op": "move", "from", "path"}`: removes the value at `from` and adds it at
    /// `path` (`from` must not be a proper prefix of `path`; onto itself, nothing changes).
    Move {
        /// Where it is.
        from: String,
        /// Where it goes.
        path: String,
    },
    /// `{"op": "copy", "from", "path"}`: adds a copy of the value at `from` at `path`.
    Copy {
        /// Where it is.
        from: String,
        /// Where the copy goes.
        path: String,
    },
    /// `{"op": "test", "path", "value"}`: the patch applies only if the value at `path`
    /// equals `value` (numbers by value: `1` equals `1.0`), else `409 patch_conflict`.
    Test {
        /// Where.
        path: String,
        /// The expected value.
        value: serde_json::Value,
    },
}
