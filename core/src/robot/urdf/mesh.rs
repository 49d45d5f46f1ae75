//! Collision meshes from bytes: the vertex positions of an STL or OBJ file
//! ([`read_mesh`]) and the convex hull of the scaled vertices ([`convex_hull`]), which is
//! what a `<mesh filename scale>` collision geometry becomes.
//!
//! The service cannot open a client's files, so clients send each mesh file's bytes with
//! the request; this module sees only those bytes and the `filename` attribute (used for
//! its extension and in messages). Pure data and arithmetic: no I/O, no panics on any
//! input, bounded work ([`MeshLimits`]).
//!
//! # Formats
//! - **Binary STL**: an 80-byte header, a little-endian `u32` triangle count, then 50
//!   bytes per triangle (normal, three vertices as `f32`, a 2-byte attribute). The file's
//!   length must be exactly `84 + 50 * count`. A file of exactly that length is read as
//!   binary even when its header starts with `solid` (many exporters write that).
//! - **ASCII STL**: `solid NAME`, then `facet normal nx ny nz` / `outer loop` / three
//!   `vertex x y z` / `endloop` / `endfacet` per triangle, then `endsolid NAME`; several
//!   solids may follow one another. Keywords are matched ignoring ASCII case; normals are
//!   parsed but not used.
//! - **Wavefront OBJ**: every `v x y z [w]` line (up to 7 numbers, for the `r g b`
//!   colours some exporters append; the first three are the position, `w` is ignored);
//!   text after `#` is a comment; every other line (faces, normals, materials...) is
//!   ignored.
//! - **Collada** (`.dae`, or a document with a `<COLLADA` element) is refused with
//!   [`MeshError::Collada`]; anything else with [`MeshError::UnknownFormat`].
//!
//! The format is chosen by content and extension (case-insensitive): `.obj` is OBJ;
//! otherwise a length matching the binary STL count makes binary STL, else text starting
//! with `solid` (no NUL byte) is ASCII STL, else a `.stl` file is reported as a broken
//! binary STL, and any other extension is [`MeshError::UnknownFormat`].
//!
//! # Errors
//! [`MeshError`] is standalone (not a [`super::UrdfError`] variant: it is about a file's
//! bytes, not an element of the document); the caller wraps it with the link's name.
//! Errors of [`read_mesh`] name the file; those of [`convex_hull`], which is not given
//! the file name, do not.

use super::MAX_LENGTH;
use crate::math::{Point3, Real, Short, Vector3};
use std::collections::{HashMap, HashSet};

/// Size limits checked before and while reading a mesh file, so a hostile file costs
/// bounded time and memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshLimits {
    /// Largest file, in bytes (checked before reading).
    pub max_bytes: usize,
    /// Most triangles: a binary STL's count (checked before reading the triangles) or an
    /// ASCII STL's facets.
    pub max_triangles: usize,
    /// Most vertices: OBJ `v` lines, and distinct vertices of any format.
    pub max_vertices: usize,
}

impl Default for MeshLimits {
    /// 16 MiB, 200,000 triangles, 200,000 vertices.
    fn default() -> Self {
        Self {
            max_bytes: 16 << 20,
            max_triangles: 200_000,
            max_vertices: 200_000,
        }
    }
}

/// A hull whose volume is below this fraction of `L^3`, `L` being the diagonal of the
/// scaled vertices' bounding box, has no volume ([`MeshError::NoVolume`]). Relative, so
/// the test does not depend on the unit; for a 1 m part it refuses slabs thinner than
/// about a picometre, i.e. only meshes that are flat up to rounding.
pub const VOLUME_TOLERANCE: Real = 1e-12;

/// Why a mesh file could not be read, or its vertices have no usable hull.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// Over a [`MeshLimits`] limit.
    #[error("mesh {file:?} has more {what} than the limit of {max}")]
    TooLarge {
        /// The `filename` given.
        file: String,
        /// `bytes`, `triangles` or `vertices`.
        what: &'static str,
        /// The limit.
        max: usize,
    },
    /// A Collada (`.dae`) file.
    #[error("mesh {file:?} is Collada (.dae), which is not supported; convert it to STL or OBJ")]
    Collada {
        /// The `filename` given.
        file: String,
    },
    /// Neither STL nor OBJ, by extension and content.
    #[error("mesh {file:?} is not an STL or OBJ file; convert it to STL or OBJ")]
    UnknownFormat {
        /// The `filename` given.
        file: String,
    },
    /// A binary STL shorter than its header and triangle count say.
    #[error(
        "binary STL {file:?} is truncated: {actual} bytes, expected {expected} for its header and {count} triangles"
    )]
    Truncated {
        /// The `filename` given.
        file: String,
        /// The triangle count in the file (0 when the file is shorter than 84 bytes).
        count: u32,
        /// `84 + 50 * count` (84 when the file is shorter than 84 bytes).
        expected: u64,
        /// The file's length.
        actual: usize,
    },
    /// A binary STL longer than its header and triangle count say.
    #[error(
        "binary STL {file:?} has {actual} bytes, but its count of {count} triangles makes {expected}"
    )]
    TrailingBytes {
        /// The `filename` given.
        file: String,
        /// The triangle count in the file.
        count: u32,
        /// `84 + 50 * count`.
        expected: u64,
        /// The file's length.
        actual: usize,
    },
    /// A text file (ASCII STL, OBJ) that does not parse.
    #[error("mesh {file:?}, line {line}: {message}")]
    Malformed {
        /// The `filename` given.
        file: String,
        /// 1-based line.
        line: usize,
        /// What was expected.
        message: String,
    },
    /// A vertex coordinate that is NaN or infinite.
    #[error("mesh {file:?}: {location} has a coordinate that is not a finite number")]
    NotFinite {
        /// The `filename` given.
        file: String,
        /// `line N` (text) or `triangle N vertex K` (binary STL, both from 0).
        location: String,
    },
    /// A file with no vertex.
    #[error("mesh {file:?} has no vertices")]
    NoVertices {
        /// The `filename` given.
        file: String,
    },
    /// A scale component that is not finite and positive.
    #[error("mesh scale [{}, {}, {}] must be finite and positive", Short(scale[0]), Short(scale[1]), Short(scale[2]))]
    InvalidScale {
        /// The scale given.
        scale: [Real; 3],
    },
    /// A vertex that is not finite, or beyond [`MAX_LENGTH`] once scaled.
    #[error(
        "mesh vertex {index} is not finite or, scaled, beyond {}",
        Short(MAX_LENGTH)
    )]
    InvalidVertex {
        /// Its index in the vertices given.
        index: usize,
    },
    /// Fewer than 4 distinct vertices, or a hull whose volume is below
    /// [`VOLUME_TOLERANCE`]` * L^3`: the vertices are (nearly) coplanar or collinear.
    #[error("mesh has no volume: its vertices are coplanar or collinear (hull volume at most {}, needed {})", Short(*volume), Short(*threshold))]
    NoVolume {
        /// The hull's volume, or an upper bound of it (0 for fewer than 4 vertices).
        volume: Real,
        /// `VOLUME_TOLERANCE * L^3`.
        threshold: Real,
    },
    /// parry3d's hull computation failed on a mesh that has volume (numerical trouble).
    #[error("the convex hull of the mesh could not be computed: {reason}")]
    Hull {
        /// parry3d's message, or what was inconsistent.
        reason: String,
    },
}

/// The distinct vertex positions of a mesh file, unscaled, in order of first appearance.
///
/// `filename` is the URDF `filename` attribute (e.g. `package://robot/meshes/link1.STL`):
/// only its extension is used, and it names the file in errors. See the
/// [module documentation](self) for the formats and how one is chosen. Exact duplicates
/// (STL repeats every shared vertex) are merged, `-0.0` counting as `0.0`.
///
/// # Errors
/// [`MeshError::TooLarge`] (checked before reading where the size is known),
/// [`MeshError::Collada`], [`MeshError::UnknownFormat`], [`MeshError::Truncated`] and
/// [`MeshError::TrailingBytes`] (binary STL length not `84 + 50 * count`),
/// [`MeshError::Malformed`] (text with the line), [`MeshError::NotFinite`],
/// [`MeshError::NoVertices`].
///
/// # Complexity
/// `O(bytes)` expected time; memory `O(distinct vertices)`.
pub fn read_mesh(
    filename: &str,
    bytes: &[u8],
    limits: &MeshLimits,
) -> Result<Vec<[Real; 3]>, MeshError> {
    let file = || filename.to_string();
    if bytes.len() > limits.max_bytes {
        return Err(MeshError::TooLarge {
            file: file(),
            what: "bytes",
            max: limits.max_bytes,
        });
    }
    let ext = extension(filename);
    if ext == "dae" || is_collada(bytes) {
        return Err(MeshError::Collada { file: file() });
    }
    let vertices = if ext == "obj" {
        read_obj(filename, bytes, limits)?
    } else if binary_stl_length_matches(bytes) {
        read_binary_stl(filename, bytes, limits)?
    } else if starts_with_solid(bytes) && !bytes.contains(&0) {
        read_ascii_stl(filename, bytes, limits)?
    } else if ext == "stl" {
        // Not text: a binary STL whose length is wrong; this reports how.
        read_binary_stl(filename, bytes, limits)?
    } else {
        return Err(MeshError::UnknownFormat { file: file() });
    };
    if vertices.is_empty() {
        return Err(MeshError::NoVertices { file: file() });
    }
    Ok(vertices)
}

/// The vertices of the convex hull of `vertices` scaled by `scale` (componentwise), in
/// the scaled coordinates: a subset of the distinct scaled vertices, in no particular
/// order, ready for a convex shape (e.g. parry3d's `ConvexPolyhedron::from_convex_hull`).
///
/// The hull is computed by parry3d (quickhull) on an affinely normalised copy of the
/// points (an affine map preserves which points are hull vertices), so that thin but
/// genuinely solid parts are not taken for flat ones by parry3d's own flatness test; the
/// points returned are the caller's scaled vertices, bit for bit.
///
/// # Volume test
/// Let `L` be the diagonal of the scaled vertices' bounding box. The mesh has no volume
/// ([`MeshError::NoVolume`]) when it has fewer than 4 distinct vertices or its hull's
/// volume is below [`VOLUME_TOLERANCE`]` * L^3`. Before calling parry3d, a cheap bound
/// settles the clearly flat cases: with `a`, `b` two far-apart vertices, `c` the vertex
/// farthest from line `ab` (distance `r`) and `h` the largest distance of a vertex from
/// plane `abc`, every vertex lies in a box of volume `8 |ab| r h`, which bounds the hull's
/// volume from above.
///
/// # Errors
/// [`MeshError::InvalidScale`] (a component not finite and positive),
/// [`MeshError::InvalidVertex`] (not finite, or beyond [`MAX_LENGTH`] once scaled),
/// [`MeshError::NoVolume`], [`MeshError::Hull`] (parry3d failed or returned a hull
/// inconsistent with its input; not expected for inputs with volume).
///
/// # Complexity
/// `O(n)` for the checks and the normalisation, then quickhull: `O(n log n)` expected,
/// `O(n^2)` worst case; `O(n)` memory.
pub fn convex_hull(vertices: &[[Real; 3]], scale: [Real; 3]) -> Result<Vec<[Real; 3]>, MeshError> {
    if scale.iter().any(|s| !s.is_finite() || *s <= 0.0) {
        return Err(MeshError::InvalidScale { scale });
    }
    let mut seen = HashSet::with_capacity(vertices.len());
    let mut pts: Vec<Vector3> = Vec::with_capacity(vertices.len());
    for (index, v) in vertices.iter().enumerate() {
        let p = [v[0] * scale[0], v[1] * scale[1], v[2] * scale[2]];
        if p.iter().any(|c| !c.is_finite() || c.abs() > MAX_LENGTH) {
            return Err(MeshError::InvalidVertex { index });
        }
        if seen.insert(key(p)) {
            pts.push(Vector3::from(p));
        }
    }
    drop(seen);
    let Some(first) = pts.first().copied() else {
        return Err(MeshError::NoVolume {
            volume: 0.0,
            threshold: 0.0,
        });
    };
    let (mut lo, mut hi) = (first, first);
    for p in &pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let diag = (hi - lo).norm();
    let threshold = VOLUME_TOLERANCE * diag * diag * diag;
    let flat = |volume: Real| {
        Err(MeshError::NoVolume {
            volume: volume.max(0.0),
            threshold,
        })
    };
    if pts.len() < 4 {
        return flat(0.0);
    }

    // A frame from far-apart vertices: a, b (|ab| >= half the diameter, and every vertex
    // within |ab| of a), c farthest from line ab, then the height h above plane abc.
    let farthest_from = |q: Vector3| {
        pts.iter()
            .copied()
            .max_by(|x, y| (x - q).norm_squared().total_cmp(&(y - q).norm_squared()))
            .unwrap_or(q)
    };
    let a = farthest_from(first);
    let b = farthest_from(a);
    let len = (b - a).norm();
    if len == 0.0 {
        return flat(0.0);
    }
    let e1 = (b - a) / len;
    let off_line = |p: &Vector3| {
        let d = p - a;
        d - e1 * d.dot(&e1)
    };
    let c = pts
        .iter()
        .copied()
        .max_by(|x, y| {
            off_line(x)
                .norm_squared()
                .total_cmp(&off_line(y).norm_squared())
        })
        .unwrap_or(a);
    let c_perp = off_line(&c);
    let r = c_perp.norm();
    // Every vertex is within r of line ab, hence within r of any plane through it: the
    // box below is at most 8 |ab| r^2. This also keeps r far above rounding, so that the
    // frame is well defined.
    let bound = 8.0 * len * r * r;
    if !bound.is_finite() || bound < threshold {
        return flat(bound);
    }
    // Gram-Schmidt once more against the rounding of `off_line`.
    let e2 = (c_perp - e1 * c_perp.dot(&e1)).normalize();
    let e3 = e1.cross(&e2).normalize();
    let height = |p: &Vector3| (p - a).dot(&e3).abs();
    let d = pts
        .iter()
        .copied()
        .max_by(|x, y| height(x).total_cmp(&height(y)))
        .unwrap_or(a);
    let h = height(&d);
    let bound = 8.0 * len * r * h;
    if !bound.is_finite() || bound < threshold || h == 0.0 {
        return flat(bound);
    }

    // The normalised copy: every coordinate in [-1, 1], the frame's extremes at +-1.
    let mut back: HashMap<[u64; 3], usize> = HashMap::with_capacity(pts.len());
    let mut normalised: Vec<Point3> = Vec::with_capacity(pts.len());
    for (i, p) in pts.iter().enumerate() {
        let d = p - a;
        let y = [d.dot(&e1) / len, d.dot(&e2) / r, d.dot(&e3) / h];
        // Two vertices a rounding apart may meet here: keep the first.
        if let std::collections::hash_map::Entry::Vacant(slot) = back.entry(key(y)) {
            slot.insert(i);
            normalised.push(Point3::from(y));
        }
    }
    // The tetrahedron abcd in normalised coordinates (a at the origin): its volume is a
    // lower bound on that of any correct hull there.
    let normal = |q: Vector3| {
        let d = q - a;
        Vector3::new(d.dot(&e1) / len, d.dot(&e2) / r, d.dot(&e3) / h)
    };
    let tetra_volume = normal(b).dot(&normal(c).cross(&normal(d))).abs() / 6.0;

    // parry3d's quickhull has panicked on degenerate inputs in the past; this call must
    // not take the service down with it.
    let hull = std::panic::catch_unwind(|| parry3d::transformation::try_convex_hull(&normalised))
        .map_err(|_| MeshError::Hull {
            reason: "parry3d panicked".into(),
        })?
        .map_err(|e| MeshError::Hull {
            reason: e.to_string(),
        })?;
    let (hull_points, triangles) = hull;
    let mut six_volume = 0.0;
    for t in &triangles {
        let corner = |k: usize| {
            hull_points
                .get(t[k] as usize)
                .map(|p| p.coords)
                .ok_or_else(|| MeshError::Hull {
                    reason: "parry3d returned a face with a missing vertex".into(),
                })
        };
        let (p0, p1, p2) = (corner(0)?, corner(1)?, corner(2)?);
        six_volume += p0.dot(&p1.cross(&p2));
    }
    let volume_normalised = six_volume.abs() / 6.0;
    if !volume_normalised.is_finite() || volume_normalised < tetra_volume * (1.0 - 1e-9) {
        return Err(MeshError::Hull {
            reason: format!(
                "parry3d returned a hull of volume {} in normalised coordinates, less than the {} of a tetrahedron of its input",
                Short(volume_normalised),
                Short(tetra_volume)
            ),
        });
    }
    let volume = volume_normalised * len * r * h;
    if !volume.is_finite() || volume < threshold {
        return flat(volume);
    }
    hull_points
        .iter()
        .map(|p| {
            back.get(&key([p.x, p.y, p.z]))
                .map(|&i| pts[i].into())
                .ok_or_else(|| MeshError::Hull {
                    reason: "parry3d returned a point that is not an input vertex".into(),
                })
        })
        .collect()
}

/// The hash key of a point: its bits, `-0.0` counting as `0.0`.
fn key(p: [Real; 3]) -> [u64; 3] {
    p.map(|c| (c + 0.0).to_bits())
}

/// The distinct vertices of a file, within the vertex limit.
struct Distinct<'a> {
    file: &'a str,
    max: usize,
    seen: HashSet<[u64; 3]>,
    out: Vec<[Real; 3]>,
}

impl<'a> Distinct<'a> {
    fn new(file: &'a str, max: usize) -> Self {
        Self {
            file,
            max,
            seen: HashSet::new(),
            out: Vec::new(),
        }
    }

    /// Adds `p` unless already present; `location` names it in a non-finite error.
    fn push(&mut self, p: [Real; 3], location: impl FnOnce() -> String) -> Result<(), MeshError> {
        if p.iter().any(|c| !c.is_finite()) {
            return Err(MeshError::NotFinite {
                file: self.file.to_string(),
                location: location(),
            });
        }
        if self.seen.insert(key(p)) {
            if self.out.len() >= self.max {
                return Err(self.too_many("vertices", self.max));
            }
            self.out.push(p);
        }
        Ok(())
    }

    fn too_many(&self, what: &'static str, max: usize) -> MeshError {
        MeshError::TooLarge {
            file: self.file.to_string(),
            what,
            max,
        }
    }
}

/// The lowercase extension of the last path segment (`""` when none).
fn extension(filename: &str) -> String {
    let last = filename.rsplit(['/', '\\']).next().unwrap_or(filename);
    match last.rsplit_once('.') {
        Some((_, ext)) => ext.to_ascii_lowercase(),
        None => String::new(),
    }
}

/// Whether the first 4 KiB hold a `<COLLADA` element.
fn is_collada(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(4096)];
    head.windows(8).any(|w| w.eq_ignore_ascii_case(b"<collada"))
}

/// Whether the file starts (after a byte order mark and ASCII white space) with
/// `solid`, ignoring case.
fn starts_with_solid(bytes: &[u8]) -> bool {
    let bytes = without_bom(bytes);
    let start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(bytes.len());
    bytes[start..]
        .get(..5)
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"))
}

/// `bytes` without a leading UTF-8 byte order mark.
fn without_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes)
}

/// `84 + 50 * count`, and the count, of a file of at least 84 bytes.
fn binary_stl_size(bytes: &[u8]) -> Option<(u32, u64)> {
    let count = u32::from_le_bytes(bytes.get(80..84)?.try_into().ok()?);
    Some((count, 84 + 50 * u64::from(count)))
}

fn binary_stl_length_matches(bytes: &[u8]) -> bool {
    binary_stl_size(bytes).is_some_and(|(_, expected)| expected == bytes.len() as u64)
}

fn read_binary_stl(
    file: &str,
    bytes: &[u8],
    limits: &MeshLimits,
) -> Result<Vec<[Real; 3]>, MeshError> {
    let Some((count, expected)) = binary_stl_size(bytes) else {
        return Err(MeshError::Truncated {
            file: file.to_string(),
            count: 0,
            expected: 84,
            actual: bytes.len(),
        });
    };
    if u64::from(count) > limits.max_triangles as u64 {
        return Err(MeshError::TooLarge {
            file: file.to_string(),
            what: "triangles",
            max: limits.max_triangles,
        });
    }
    let actual = bytes.len();
    if (actual as u64) < expected {
        return Err(MeshError::Truncated {
            file: file.to_string(),
            count,
            expected,
            actual,
        });
    }
    if actual as u64 > expected {
        return Err(MeshError::TrailingBytes {
            file: file.to_string(),
            count,
            expected,
            actual,
        });
    }
    let mut distinct = Distinct::new(file, limits.max_vertices);
    for (t, tri) in bytes[84..].chunks_exact(50).enumerate() {
        // Skip the normal (12 bytes); three vertices of three f32 each.
        for k in 0..3 {
            let at = 12 + 12 * k;
            let coord = |j: usize| {
                let s = at + 4 * j;
                let raw = [tri[s], tri[s + 1], tri[s + 2], tri[s + 3]];
                Real::from(f32::from_le_bytes(raw))
            };
            distinct.push([coord(0), coord(1), coord(2)], || {
                format!("triangle {t} vertex {k}")
            })?;
        }
    }
    Ok(distinct.out)
}

/// White-space separated words of a text, with their 1-based line.
struct Words<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Words<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Self {
            bytes,
            pos: 0,
            line: 1,
        }
    }
}

impl<'a> Iterator for Words<'a> {
    type Item = (&'a [u8], usize);

    fn next(&mut self) -> Option<Self::Item> {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        if self.pos >= self.bytes.len() {
            return None;
        }
        let start = self.pos;
        while self
            .bytes
            .get(self.pos)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.pos += 1;
        }
        Some((&self.bytes[start..self.pos], self.line))
    }
}

/// A number word (Rust's `f64` syntax, which also accepts `nan` and `inf`: those are
/// refused later as not finite).
fn parse_number(word: &[u8]) -> Option<Real> {
    std::str::from_utf8(word).ok()?.parse().ok()
}

fn read_ascii_stl(
    file: &str,
    bytes: &[u8],
    limits: &MeshLimits,
) -> Result<Vec<[Real; 3]>, MeshError> {
    let mut words = Words::new(without_bom(bytes)).peekable();
    let mut distinct = Distinct::new(file, limits.max_vertices);
    let mut last_line = 1;
    let malformed = |line: usize, message: String| MeshError::Malformed {
        file: file.to_string(),
        line,
        message,
    };
    // The next word, which must be `keyword`.
    let expect = |words: &mut std::iter::Peekable<Words<'_>>,
                  keyword: &str,
                  last_line: &mut usize|
     -> Result<usize, MeshError> {
        match words.next() {
            Some((w, line)) if w.eq_ignore_ascii_case(keyword.as_bytes()) => {
                *last_line = line;
                Ok(line)
            }
            Some((w, line)) => Err(malformed(
                line,
                format!(
                    "expected {keyword:?}, found {:?}",
                    String::from_utf8_lossy(w)
                ),
            )),
            None => Err(malformed(
                *last_line,
                format!("the file ends where {keyword:?} was expected (truncated?)"),
            )),
        }
    };
    let mut triangles = 0usize;
    loop {
        // `solid NAME...`: the name is the rest of the line.
        let line = expect(&mut words, "solid", &mut last_line)?;
        while words.next_if(|&(_, l)| l == line).is_some() {}
        loop {
            let Some((w, line)) = words.next() else {
                return Err(malformed(
                    last_line,
                    "the file ends before \"endsolid\" (truncated?)".into(),
                ));
            };
            last_line = line;
            if w.eq_ignore_ascii_case(b"endsolid") {
                while words.next_if(|&(_, l)| l == line).is_some() {}
                break;
            }
            if !w.eq_ignore_ascii_case(b"facet") {
                return Err(malformed(
                    line,
                    format!(
                        "expected \"facet\" or \"endsolid\", found {:?}",
                        String::from_utf8_lossy(w)
                    ),
                ));
            }
            triangles += 1;
            if triangles > limits.max_triangles {
                return Err(distinct.too_many("triangles", limits.max_triangles));
            }
            expect(&mut words, "normal", &mut last_line)?;
            numbers(&mut words, &mut last_line, file)?;
            expect(&mut words, "outer", &mut last_line)?;
            expect(&mut words, "loop", &mut last_line)?;
            for _ in 0..3 {
                let line = expect(&mut words, "vertex", &mut last_line)?;
                let p = numbers(&mut words, &mut last_line, file)?;
                distinct.push(p, || format!("line {line}"))?;
            }
            expect(&mut words, "endloop", &mut last_line)?;
            expect(&mut words, "endfacet", &mut last_line)?;
        }
        if words.peek().is_none() {
            return Ok(distinct.out);
        }
    }
}

/// Three number words (ASCII STL).
fn numbers(
    words: &mut std::iter::Peekable<Words<'_>>,
    last_line: &mut usize,
    file: &str,
) -> Result<[Real; 3], MeshError> {
    let mut out = [0.0; 3];
    for slot in &mut out {
        let (w, line) = words.next().ok_or_else(|| MeshError::Malformed {
            file: file.to_string(),
            line: *last_line,
            message: "the file ends where a number was expected (truncated?)".into(),
        })?;
        *last_line = line;
        *slot = parse_number(w).ok_or_else(|| MeshError::Malformed {
            file: file.to_string(),
            line,
            message: format!("expected a number, found {:?}", String::from_utf8_lossy(w)),
        })?;
    }
    Ok(out)
}

fn read_obj(file: &str, bytes: &[u8], limits: &MeshLimits) -> Result<Vec<[Real; 3]>, MeshError> {
    let mut distinct = Distinct::new(file, limits.max_vertices);
    let mut v_lines = 0usize;
    for (index, raw) in without_bom(bytes).split(|&b| b == b'\n').enumerate() {
        let line = index + 1;
        let content = raw.split(|&b| b == b'#').next().unwrap_or(raw);
        let mut words = content
            .split(|b| b.is_ascii_whitespace())
            .filter(|w| !w.is_empty());
        if words.next() != Some(b"v".as_slice()) {
            continue;
        }
        v_lines += 1;
        if v_lines > limits.max_vertices {
            return Err(distinct.too_many("vertices", limits.max_vertices));
        }
        let mut values = [0.0; 7];
        let mut n = 0;
        for w in words {
            let malformed = |message: String| MeshError::Malformed {
                file: file.to_string(),
                line,
                message,
            };
            if n == values.len() {
                return Err(malformed("a \"v\" line has more than 7 numbers".into()));
            }
            values[n] = parse_number(w).ok_or_else(|| {
                malformed(format!(
                    "expected a number, found {:?}",
                    String::from_utf8_lossy(w)
                ))
            })?;
            n += 1;
        }
        if n < 3 {
            return Err(MeshError::Malformed {
                file: file.to_string(),
                line,
                message: format!("a \"v\" line needs x y z, found {n} numbers"),
            });
        }
        distinct.push([values[0], values[1], values[2]], || format!("line {line}"))?;
    }
    Ok(distinct.out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    type Triangle = [[f32; 3]; 3];

    /// The unit cube `[0, 1]^3` as 12 triangles.
    fn cube() -> Vec<Triangle> {
        let corner = |i: usize| [(i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32];
        let quads = [
            [0, 2, 6, 4],
            [1, 3, 7, 5],
            [0, 1, 5, 4],
            [2, 3, 7, 6],
            [0, 1, 3, 2],
            [4, 5, 7, 6],
        ];
        quads
            .iter()
            .flat_map(|q| {
                [
                    [corner(q[0]), corner(q[1]), corner(q[2])],
                    [corner(q[0]), corner(q[2]), corner(q[3])],
                ]
            })
            .collect()
    }

    fn binary_stl(header: &[u8], triangles: &[Triangle]) -> Vec<u8> {
        let mut out = header.to_vec();
        out.resize(80, b' ');
        out.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
        for t in triangles {
            out.extend_from_slice(&[0; 12]);
            for v in t {
                for c in v {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
            out.extend_from_slice(&[0; 2]);
        }
        out
    }

    fn ascii_stl(triangles: &[Triangle]) -> String {
        let mut s = String::from("solid cube exported by a test\n");
        for t in triangles {
            s += "  facet normal 0 0 0\n    outer loop\n";
            for v in t {
                s += &format!("      vertex {} {} {}\n", v[0], v[1], v[2]);
            }
            s += "    endloop\n  endfacet\n";
        }
        s + "endsolid cube\n"
    }

    fn cube_obj() -> String {
        let mut s = String::from("# a cube\nmtllib cube.mtl\no cube\n");
        for i in 0..8 {
            s += &format!("v {} {} {} 1.0\n", i & 1, (i >> 1) & 1, (i >> 2) & 1);
        }
        s + "vn 0 0 1\nvt 0 0\nf 1 2 4 3\nf 5 6 8 7\n"
    }

    fn sorted(mut v: Vec<[Real; 3]>) -> Vec<[Real; 3]> {
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v
    }

    fn unit_cube_corners() -> Vec<[Real; 3]> {
        sorted(
            (0..8)
                .map(|i| {
                    [
                        (i & 1) as Real,
                        ((i >> 1) & 1) as Real,
                        ((i >> 2) & 1) as Real,
                    ]
                })
                .collect(),
        )
    }

    fn read(name: &str, bytes: &[u8]) -> Result<Vec<[Real; 3]>, MeshError> {
        read_mesh(name, bytes, &MeshLimits::default())
    }

    #[test]
    fn binary_stl_cube_has_eight_hull_vertices() {
        let bytes = binary_stl(b"binary cube", &cube());
        assert_eq!(bytes.len(), 84 + 12 * 50);
        let vertices = read("package://robot/meshes/cube.STL", &bytes).unwrap();
        assert_eq!(sorted(vertices.clone()), unit_cube_corners());
        let hull = convex_hull(&vertices, [1.0; 3]).unwrap();
        assert_eq!(sorted(hull.clone()), unit_cube_corners());
        // The collision module builds its shape from these points.
        let pts: Vec<Point3> = hull.iter().map(|&p| Point3::from(p)).collect();
        assert!(parry3d::shape::ConvexPolyhedron::from_convex_hull(&pts).is_some());
    }

    #[test]
    fn ascii_stl_and_obj_cubes_match_the_binary_one() {
        let ascii = read("cube.stl", ascii_stl(&cube()).as_bytes()).unwrap();
        assert_eq!(sorted(ascii.clone()), unit_cube_corners());
        assert_eq!(
            sorted(convex_hull(&ascii, [1.0; 3]).unwrap()),
            unit_cube_corners()
        );
        let obj = read("meshes/Cube.OBJ", cube_obj().as_bytes()).unwrap();
        assert_eq!(obj.len(), 8);
        assert_eq!(sorted(obj.clone()), unit_cube_corners());
        assert_eq!(
            sorted(convex_hull(&obj, [1.0; 3]).unwrap()),
            unit_cube_corners()
        );
    }

    #[test]
    fn ascii_stl_accepts_several_solids_and_any_case() {
        let text = "\u{feff}".to_string()
            + &ascii_stl(&cube()[..6])
            + &ascii_stl(&cube()[6..]).to_uppercase();
        let v = read("cube.stl", text.as_bytes()).unwrap();
        assert_eq!(sorted(v), unit_cube_corners());
    }

    #[test]
    fn scale_stretches_the_hull() {
        let v = read("cube.stl", &binary_stl(b"", &cube())).unwrap();
        let hull = convex_hull(&v, [2.0, 1.0, 1.0]).unwrap();
        assert_eq!(hull.len(), 8);
        let xs: Vec<Real> = hull.iter().map(|p| p[0]).collect();
        assert_eq!(xs.iter().copied().fold(Real::INFINITY, Real::min), 0.0);
        assert_eq!(xs.iter().copied().fold(Real::NEG_INFINITY, Real::max), 2.0);
        for p in &hull {
            assert!(p[1] == 0.0 || p[1] == 1.0);
            assert!(p[2] == 0.0 || p[2] == 1.0);
        }
    }

    #[test]
    fn interior_points_are_not_hull_vertices() {
        let mut v = unit_cube_corners();
        v.extend([[0.5, 0.5, 0.5], [0.25, 0.75, 0.5], [0.5, 0.5, 0.0]]);
        assert_eq!(
            sorted(convex_hull(&v, [1.0; 3]).unwrap()),
            unit_cube_corners()
        );
    }

    #[test]
    fn a_thin_tilted_plate_still_has_volume() {
        // 1 x 1 x 1e-5, turned about two axes: parry3d alone calls such a point set
        // flat; the normalisation keeps it solid.
        let rot = crate::math::UnitQuaternion::from_euler_angles(0.3, 0.7, 0.1);
        let v: Vec<[Real; 3]> = unit_cube_corners()
            .iter()
            .map(|p| (rot * Vector3::new(p[0], p[1], p[2] * 1e-5)).into())
            .collect();
        let hull = convex_hull(&v, [1.0; 3]).unwrap();
        assert_eq!(sorted(hull), sorted(v.clone()));
    }

    #[test]
    fn truncated_binary_stl_is_refused() {
        let bytes = binary_stl(b"", &cube());
        let cut = &bytes[..bytes.len() - 10];
        match read("cube.stl", cut) {
            Err(MeshError::Truncated {
                count: 12,
                expected: 684,
                actual: 674,
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
        match read("cube.stl", &bytes[..50]) {
            Err(MeshError::Truncated {
                expected: 84,
                actual: 50,
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            read("cube.stl", b""),
            Err(MeshError::Truncated { .. })
        ));
    }

    #[test]
    fn a_count_that_does_not_match_the_length_is_refused() {
        let mut bytes = binary_stl(b"", &cube());
        bytes[80..84].copy_from_slice(&13u32.to_le_bytes());
        let err = read("cube.stl", &bytes).unwrap_err();
        assert!(
            matches!(err, MeshError::Truncated { count: 13, .. }),
            "{err:?}"
        );
        assert!(err.to_string().contains("cube.stl"), "{err}");
        bytes[80..84].copy_from_slice(&11u32.to_le_bytes());
        let err = read("cube.stl", &bytes).unwrap_err();
        assert!(
            matches!(
                err,
                MeshError::TrailingBytes {
                    count: 11,
                    expected: 634,
                    actual: 684,
                    ..
                }
            ),
            "{err:?}"
        );
    }

    #[test]
    fn non_finite_vertices_are_refused() {
        let mut tris = cube();
        tris[3][1][2] = f32::NAN;
        let err = read("cube.stl", &binary_stl(b"", &tris)).unwrap_err();
        assert_eq!(
            err,
            MeshError::NotFinite {
                file: "cube.stl".into(),
                location: "triangle 3 vertex 1".into()
            }
        );
        tris[3][1][2] = f32::INFINITY;
        assert!(matches!(
            read("cube.stl", &binary_stl(b"", &tris)),
            Err(MeshError::NotFinite { .. })
        ));
        let text = ascii_stl(&cube()).replacen("vertex 0 0 0", "vertex 0 nan 0", 1);
        assert!(matches!(
            read("cube.stl", text.as_bytes()),
            Err(MeshError::NotFinite { .. })
        ));
        let obj = "v 0 0 0\nv 1 inf 0\n";
        match read("m.obj", obj.as_bytes()) {
            Err(MeshError::NotFinite { location, .. }) => assert_eq!(location, "line 2"),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            convex_hull(&[[0.0; 3], [Real::NAN, 0.0, 0.0]], [1.0; 3]),
            Err(MeshError::InvalidVertex { index: 1 })
        );
        assert!(matches!(
            convex_hull(&unit_cube_corners(), [1.0, 0.0, 1.0]),
            Err(MeshError::InvalidScale { .. })
        ));
        assert!(matches!(
            convex_hull(&unit_cube_corners(), [1.0, Real::NAN, 1.0]),
            Err(MeshError::InvalidScale { .. })
        ));
        assert_eq!(
            convex_hull(&[[1e300, 0.0, 0.0]], [1e10, 1.0, 1.0]),
            Err(MeshError::InvalidVertex { index: 0 })
        );
    }

    #[test]
    fn flat_meshes_have_no_volume() {
        let square = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 0\nf 1 2 3 4\n";
        let v = read("square.obj", square.as_bytes()).unwrap();
        assert!(matches!(
            convex_hull(&v, [1.0; 3]),
            Err(MeshError::NoVolume { .. })
        ));
        // Flat up to rounding, tilted.
        let rot = crate::math::UnitQuaternion::from_euler_angles(0.3, 0.7, 0.1);
        let tilted: Vec<[Real; 3]> = v.iter().map(|p| (rot * Vector3::from(*p)).into()).collect();
        assert!(matches!(
            convex_hull(&tilted, [1.0; 3]),
            Err(MeshError::NoVolume { .. })
        ));
        let line: Vec<[Real; 3]> = (0..10).map(|i| [i as Real, 2.0 * i as Real, 0.0]).collect();
        let r = convex_hull(&line, [1.0; 3]);
        assert!(matches!(r, Err(MeshError::NoVolume { .. })), "{r:?}");
        let few = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(matches!(
            convex_hull(&few, [1.0; 3]),
            Err(MeshError::NoVolume { .. })
        ));
        assert!(matches!(
            convex_hull(&[], [1.0; 3]),
            Err(MeshError::NoVolume { .. })
        ));
        // Duplicates do not count: one point given five times.
        assert!(matches!(
            convex_hull(&[[1.0, 2.0, 3.0]; 5], [1.0; 3]),
            Err(MeshError::NoVolume { .. })
        ));
    }

    #[test]
    fn limits_are_enforced() {
        let small = MeshLimits {
            max_triangles: 11,
            ..MeshLimits::default()
        };
        let err = read_mesh("cube.stl", &binary_stl(b"", &cube()), &small).unwrap_err();
        assert!(
            matches!(
                err,
                MeshError::TooLarge {
                    what: "triangles",
                    max: 11,
                    ..
                }
            ),
            "{err:?}"
        );
        let err = read_mesh("cube.stl", ascii_stl(&cube()).as_bytes(), &small).unwrap_err();
        assert!(
            matches!(
                err,
                MeshError::TooLarge {
                    what: "triangles",
                    ..
                }
            ),
            "{err:?}"
        );
        // A huge count in a short file is refused by the limit, before anything else.
        let mut bytes = binary_stl(b"", &cube());
        bytes[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(
            read("cube.stl", &bytes),
            Err(MeshError::TooLarge {
                what: "triangles",
                ..
            })
        ));
        let few_vertices = MeshLimits {
            max_vertices: 7,
            ..MeshLimits::default()
        };
        for (name, bytes) in [
            ("cube.stl", binary_stl(b"", &cube())),
            ("cube.stl", ascii_stl(&cube()).into_bytes()),
            ("cube.obj", cube_obj().into_bytes()),
        ] {
            let err = read_mesh(name, &bytes, &few_vertices).unwrap_err();
            assert!(
                matches!(
                    err,
                    MeshError::TooLarge {
                        what: "vertices",
                        max: 7,
                        ..
                    }
                ),
                "{err:?}"
            );
        }
        let tiny = MeshLimits {
            max_bytes: 100,
            ..MeshLimits::default()
        };
        let err = read_mesh("cube.stl", &binary_stl(b"", &cube()), &tiny).unwrap_err();
        assert!(
            matches!(
                err,
                MeshError::TooLarge {
                    what: "bytes",
                    max: 100,
                    ..
                }
            ),
            "{err:?}"
        );
        assert_eq!(
            MeshLimits::default(),
            MeshLimits {
                max_bytes: 16 << 20,
                max_triangles: 200_000,
                max_vertices: 200_000
            }
        );
    }

    #[test]
    fn binary_stl_with_a_solid_header_is_binary() {
        let bytes = binary_stl(b"solid cube, as SolidWorks writes it", &cube());
        let v = read("cube.stl", &bytes).unwrap();
        assert_eq!(sorted(v), unit_cube_corners());
        // And a broken one is reported as a broken binary STL, not as bad text.
        let err = read("cube.stl", &bytes[..bytes.len() - 1]).unwrap_err();
        assert!(
            matches!(err, MeshError::Truncated { count: 12, .. }),
            "{err:?}"
        );
    }

    #[test]
    fn text_errors_name_the_line() {
        let text = ascii_stl(&cube()).replacen("endloop", "endlop", 1);
        match read("cube.stl", text.as_bytes()) {
            Err(MeshError::Malformed {
                line: 7, message, ..
            }) => {
                assert!(message.contains("endloop"), "{message}")
            }
            other => panic!("{other:?}"),
        }
        // Cut in the middle of a facet, and before `endsolid`.
        let text = ascii_stl(&cube());
        let cut = &text[..text.len() / 2];
        assert!(matches!(
            read("cube.stl", cut.as_bytes()),
            Err(MeshError::Malformed { .. })
        ));
        let cut = text.trim_end().strip_suffix("endsolid cube").unwrap();
        let err = read("cube.stl", cut.as_bytes()).unwrap_err();
        assert!(err.to_string().contains("endsolid"), "{err}");
        let obj = "v 0 0 0\nv 1 x 0\n";
        assert!(matches!(
            read("m.obj", obj.as_bytes()),
            Err(MeshError::Malformed { line: 2, .. })
        ));
        assert!(matches!(
            read("m.obj", b"v 1 2\n"),
            Err(MeshError::Malformed { line: 1, .. })
        ));
        assert!(matches!(
            read("m.obj", b"v 1 2 3 4 5 6 7 8\n"),
            Err(MeshError::Malformed { line: 1, .. })
        ));
        // Colours after the position are accepted; comments are cut.
        let v = read("m.obj", b"v 1 2 3 0.5 0.5 0.5 # red\r\nv 4 5 6#x\n").unwrap();
        assert_eq!(v, [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
    }

    #[test]
    fn other_formats_are_refused() {
        let dae = b"<?xml version=\"1.0\"?>\n<COLLADA xmlns=\"...\" version=\"1.4.1\">";
        let err = read("package://r/meshes/link0.dae", dae).unwrap_err();
        assert!(matches!(err, MeshError::Collada { .. }));
        assert!(err.to_string().contains("STL or OBJ"), "{err}");
        assert!(err.to_string().contains("link0.dae"), "{err}");
        // By content too.
        assert!(matches!(
            read("link0.mesh", dae),
            Err(MeshError::Collada { .. })
        ));
        assert!(matches!(
            read("link0.ply", b"ply\nformat ascii 1.0\n"),
            Err(MeshError::UnknownFormat { .. })
        ));
        assert!(matches!(
            read("empty.obj", b""),
            Err(MeshError::NoVertices { .. })
        ));
        assert!(matches!(
            read("none.stl", &binary_stl(b"", &[])),
            Err(MeshError::NoVertices { .. })
        ));
        // No extension, but STL content.
        let v = read("cube", &binary_stl(b"", &cube())).unwrap();
        assert_eq!(v.len(), 8);
    }

    proptest! {
        #[test]
        fn garbage_never_panics(
            bytes in prop::collection::vec(any::<u8>(), 0..600),
            name in prop::sample::select(vec!["m.stl", "m.obj", "m.dae", "m", "m.STL"]),
            solid in any::<bool>(),
            count_fits in any::<bool>(),
        ) {
            let mut bytes = bytes;
            if solid {
                bytes.splice(0..0, b"solid ".iter().copied());
            }
            if count_fits && bytes.len() >= 84 {
                // Make the length match a binary STL count, to reach the triangle reader.
                let n = (bytes.len() - 84) / 50;
                bytes.truncate(84 + 50 * n);
                bytes[80..84].copy_from_slice(&(n as u32).to_le_bytes());
            }
            if let Ok(v) = read_mesh(name, &bytes, &MeshLimits::default()) {
                prop_assert!(!v.is_empty());
                let _ = convex_hull(&v, [1.0; 3]);
            }
        }

        #[test]
        fn hull_vertices_are_input_vertices(
            points in prop::collection::vec(prop::array::uniform3(-10i32..10), 0..40),
            scale in prop::array::uniform3(0.01f64..100.0),
        ) {
            let v: Vec<[Real; 3]> = points.iter().map(|p| p.map(|c| Real::from(c) * 0.1)).collect();
            match convex_hull(&v, scale) {
                Ok(hull) => {
                    prop_assert!(hull.len() >= 4);
                    for p in &hull {
                        prop_assert!(v.iter().any(|q| [q[0] * scale[0], q[1] * scale[1], q[2] * scale[2]] == *p));
                    }
                }
                Err(MeshError::NoVolume { .. }) => {}
                Err(e) => prop_assert!(false, "{e}"),
            }
        }
    }
}
