//! The prepared-roadmap storage format: a versioned, checksummed header, then raw
//! little-endian arrays read back with one `read_exact` each (no per-element parsing).
//!
//! ```text
//! offset  size  field
//! 0       8     magic "ARMPLAN\0"
//! 8       4     format version (u32)
//! 12      32    scene hash
//! 44      4     dof            48  4  points      52  4  nodes     56  4  edges
//! 60      4     next-hop width (2 or 4 bytes, [`NextHop::entry_bytes`] of the node count)
//! 64      4     collision-model version ([`crate::collision::MODEL_VERSION`])
//! 68      4     reserved (0)
//! 72      8     payload length (u64)
//! 80      8     payload checksum (xxh3-64 of the payload)
//! 88      8     header checksum (xxh3-64 of bytes 0..88)
//! 96      ...   payload: stats (fixed 20 x 8 bytes), points f64 x 3, node points u32,
//!               node configs f64 x dof, edges (u32, u32, f32), node sheets u8 (padded
//!               to 8), distances f32 x nodes^2, next hops u16/u32 x nodes^2 (padded)
//! ```
//! A file that is truncated, corrupt (either checksum), of another format version, of
//! another collision-model version (its edges were certified by another checker) or of
//! another scene is a typed [`StorageError`], never a panic. Writes go to a temporary file
//! in the same directory, are synced, then renamed over the target ([`save_atomic`]).

use super::{BuildStats, Roadmap, StageTimes};
use crate::all_pairs::{AllPairs, NextHop};
use crate::math::{MAX_DOF, Real};
use std::io::{self, Read, Write};
use std::path::Path;
use xxhash_rust::xxh3::{Xxh3, xxh3_64};

/// File magic.
pub const MAGIC: [u8; 8] = *b"ARMPLAN\0";
/// Current format version; any other is rejected.
pub const FORMAT_VERSION: u32 = 4;
const HEADER_LEN: usize = 96;
/// Bytes read per `read_exact` call when loading arrays.
const READ_CHUNK_BYTES: usize = 16 << 20;
const STATS_WORDS: usize = 23;
/// The most nodes a stored roadmap may declare.
pub const MAX_NODES: usize = 200_000;

/// Why a stored roadmap could not be read.
#[derive(Debug, thiserror::Error)]
pub enum StorageError {
    /// An I/O error (other than a short file).
    #[error("i/o: {0}")]
    Io(#[from] io::Error),
    /// Not a roadmap file.
    #[error("not an armplan roadmap file (bad magic)")]
    BadMagic,
    /// Written by another format version.
    #[error("format version {found}, expected {FORMAT_VERSION}")]
    Version {
        /// Version in the file.
        found: u32,
    },
    /// Written under another collision model: its certified edges are not trusted.
    #[error(
        "collision-model version {found}, expected {}",
        crate::collision::MODEL_VERSION
    )]
    CollisionModel {
        /// Version in the file.
        found: u32,
    },
    /// The file ends early or has trailing bytes.
    #[error("the file is truncated or has trailing bytes")]
    Truncated,
    /// A checksum does not match.
    #[error("checksum mismatch ({0})")]
    Checksum(&'static str),
    /// The file belongs to another scene.
    #[error("the file holds another scene")]
    OtherScene,
    /// The header or arrays are inconsistent.
    #[error("corrupt roadmap: {0}")]
    Corrupt(String),
}

/// Serialises `roadmap` for scene `hash` into `w`.
///
/// # Errors
/// I/O errors of `w`.
pub fn write(roadmap: &Roadmap, hash: &[u8; 32], w: &mut impl Write) -> io::Result<()> {
    let Some(tables) = roadmap.tables.as_ref() else {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "the roadmap's tables are not computed yet",
        ));
    };
    let payload = payload_parts(roadmap, tables);
    let payload_len: u64 = payload.iter().map(|p| p.len() as u64).sum();
    let mut hasher = Xxh3::new();
    for p in &payload {
        hasher.update(p);
    }
    let mut header = Vec::with_capacity(HEADER_LEN);
    header.extend_from_slice(&MAGIC);
    header.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    header.extend_from_slice(hash);
    for v in [
        roadmap.dof,
        roadmap.points.len(),
        roadmap.node_count(),
        roadmap.edges.len(),
        next_width(tables.next_hop_raw()),
    ] {
        header.extend_from_slice(&(v as u32).to_le_bytes());
    }
    header.extend_from_slice(&crate::collision::MODEL_VERSION.to_le_bytes());
    header.extend_from_slice(&0u32.to_le_bytes());
    header.extend_from_slice(&payload_len.to_le_bytes());
    header.extend_from_slice(&hasher.digest().to_le_bytes());
    let hc = xxh3_64(&header);
    header.extend_from_slice(&hc.to_le_bytes());
    debug_assert_eq!(header.len(), HEADER_LEN);
    w.write_all(&header)?;
    for p in &payload {
        w.write_all(p)?;
    }
    Ok(())
}

fn next_width(n: &NextHop) -> usize {
    match n {
        NextHop::U16(_) => 2,
        NextHop::U32(_) => 4,
    }
}

fn pad8(len: usize) -> usize {
    (8 - len % 8) % 8
}

const ZEROS: [u8; 8] = [0; 8];

fn payload_parts<'a>(r: &'a Roadmap, tables: &'a AllPairs) -> Vec<std::borrow::Cow<'a, [u8]>> {
    use std::borrow::Cow;
    let s = &r.stats;
    let t = &s.timing_ms;
    let stats: [u64; STATS_WORDS] = [
        s.points as u64,
        s.nodes as u64,
        s.candidate_edges as u64,
        s.kept_edges as u64,
        s.self_motion_edges as u64,
        s.components as u64,
        s.largest_component as u64,
        s.table_bytes as u64,
        s.duplicate_points as u64,
        s.flat_fallback as u64,
        crate::all_pairs::Engine::code_of_name(s.engine) as u64,
        s.sample_attempts,
        t.sampling.to_bits(),
        t.delaunay.to_bits(),
        t.continuation.to_bits(),
        t.edges.to_bits(),
        t.tables.to_bits(),
        t.total.to_bits(),
        s.sampled_nodes as u64,
        s.joint_layer_edges as u64,
        s.blocked_nodes as u64,
        s.blocked_edges as u64,
        t.scene.to_bits(),
    ];
    let mut edges = Vec::with_capacity(r.edges.len() * 12);
    for &(a, b, w) in &r.edges {
        edges.extend_from_slice(&a.to_le_bytes());
        edges.extend_from_slice(&b.to_le_bytes());
        edges.extend_from_slice(&w.to_le_bytes());
    }
    let mut parts: Vec<Cow<'_, [u8]>> = vec![
        Cow::Owned(to_le_bytes_u64(&stats).into_owned()),
        to_le_bytes_f64(bytemuck::cast_slice(&r.points)),
        to_le_bytes_u32(&r.node_point),
        to_le_bytes_f64(&r.node_configs),
    ];
    parts.push(Cow::Owned(edges));
    parts.push(Cow::Borrowed(&r.node_sheet));
    parts.push(Cow::Borrowed(&ZEROS[..pad8(r.node_sheet.len())]));
    parts.push(to_le_bytes_f32(tables.dist_slice()));
    match tables.next_hop_raw() {
        NextHop::U16(v) => {
            parts.push(to_le_bytes_u16(v));
            parts.push(Cow::Borrowed(&ZEROS[..pad8(v.len() * 2)]));
        }
        NextHop::U32(v) => {
            parts.push(to_le_bytes_u32(v));
            parts.push(Cow::Borrowed(&ZEROS[..pad8(v.len() * 4)]));
        }
    }
    parts
}

macro_rules! le_codec {
    ($to:ident, $from:ident, $t:ty) => {
        fn $to(v: &[$t]) -> std::borrow::Cow<'_, [u8]> {
            if cfg!(target_endian = "little") {
                std::borrow::Cow::Borrowed(bytemuck::cast_slice(v))
            } else {
                std::borrow::Cow::Owned(v.iter().flat_map(|x| x.to_le_bytes()).collect())
            }
        }
        /// Reads `len` values into a typed buffer, a large chunk per `read_exact`: the
        /// buffer grows with the data actually read, so a header that lies about the
        /// counts cannot make the reader allocate more than the stream holds.
        fn $from(r: &mut impl Read, len: usize) -> Result<Vec<$t>, StorageError> {
            let chunk = READ_CHUNK_BYTES / std::mem::size_of::<$t>();
            let mut v: Vec<$t> = Vec::with_capacity(len.min(chunk));
            while v.len() < len {
                let start = v.len();
                let end = (start + chunk).min(len);
                v.resize(end, <$t>::default());
                read_exact(r, bytemuck::cast_slice_mut(&mut v[start..end]))?;
            }
            if cfg!(target_endian = "big") {
                for x in &mut v {
                    *x = <$t>::from_le_bytes(x.to_ne_bytes());
                }
            }
            Ok(v)
        }
    };
}
le_codec!(to_le_bytes_f64, read_f64s, f64);
le_codec!(to_le_bytes_f32, read_f32s, f32);
le_codec!(to_le_bytes_u32, read_u32s, u32);
le_codec!(to_le_bytes_u16, read_u16s, u16);

fn read_exact(r: &mut impl Read, buf: &mut [u8]) -> Result<(), StorageError> {
    r.read_exact(buf).map_err(|e| match e.kind() {
        io::ErrorKind::UnexpectedEof => StorageError::Truncated,
        _ => StorageError::Io(e),
    })
}

/// A reader that hashes what passes through it.
struct Hashing<R> {
    inner: R,
    hasher: Xxh3,
}

impl<R: Read> Read for Hashing<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.hasher.update(&buf[..n]);
        Ok(n)
    }
}

/// Reads a roadmap; with `expected` set, a file of another scene is rejected.
///
/// # Errors
/// [`StorageError`] for every way the bytes can be wrong.
pub fn read(
    r: &mut impl Read,
    expected: Option<&[u8; 32]>,
) -> Result<(Roadmap, [u8; 32]), StorageError> {
    let mut header = [0u8; HEADER_LEN];
    read_exact(r, &mut header)?;
    if header[..8] != MAGIC {
        return Err(StorageError::BadMagic);
    }
    let u32_at = |o: usize| u32::from_le_bytes(header[o..o + 4].try_into().expect("4 bytes"));
    let u64_at = |o: usize| u64::from_le_bytes(header[o..o + 8].try_into().expect("8 bytes"));
    let version = u32_at(8);
    if version != FORMAT_VERSION {
        return Err(StorageError::Version { found: version });
    }
    if xxh3_64(&header[..88]) != u64_at(88) {
        return Err(StorageError::Checksum("header"));
    }
    let model = u32_at(64);
    if model != crate::collision::MODEL_VERSION {
        return Err(StorageError::CollisionModel { found: model });
    }
    let mut hash = [0u8; 32];
    hash.copy_from_slice(&header[12..44]);
    if expected.is_some_and(|e| *e != hash) {
        return Err(StorageError::OtherScene);
    }
    let (dof, points, nodes, edges, width) = (
        u32_at(44) as usize,
        u32_at(48) as usize,
        u32_at(52) as usize,
        u32_at(56) as usize,
        u32_at(60) as usize,
    );
    let corrupt = |m: &str| StorageError::Corrupt(m.to_string());
    if dof == 0 || dof > MAX_DOF {
        return Err(corrupt("dof out of range"));
    }
    if nodes > MAX_NODES || points > MAX_NODES || edges > MAX_NODES * 64 {
        return Err(corrupt("counts out of range"));
    }
    if width != NextHop::entry_bytes(nodes) {
        return Err(corrupt("next-hop width does not match the node count"));
    }
    let n2 = nodes * nodes;
    let payload_len = STATS_WORDS * 8
        + points * 24
        + nodes * 4
        + nodes * dof * 8
        + edges * 12
        + nodes
        + pad8(nodes)
        + n2 * 4
        + n2 * width
        + pad8(n2 * width);
    if payload_len as u64 != u64_at(72) {
        return Err(corrupt("payload length does not match the counts"));
    }
    let mut hr = Hashing {
        inner: r,
        hasher: Xxh3::new(),
    };
    let stats_words = read_u64s(&mut hr, STATS_WORDS)?;
    let point_values = read_f64s(&mut hr, points * 3)?;
    let node_point = read_u32s(&mut hr, nodes)?;
    let node_configs = read_f64s(&mut hr, nodes * dof)?;
    let edge_words = read_u32s(&mut hr, edges * 3)?;
    let mut node_sheet = vec![0u8; nodes + pad8(nodes)];
    read_exact(&mut hr, &mut node_sheet)?;
    node_sheet.truncate(nodes);
    let dist = read_f32s(&mut hr, n2)?;
    let next = if width == 2 {
        let v = read_u16s(&mut hr, n2)?;
        let mut pad = [0u8; 8];
        read_exact(&mut hr, &mut pad[..pad8(n2 * 2)])?;
        NextHop::U16(v)
    } else {
        NextHop::U32(read_u32s(&mut hr, n2)?)
    };
    let digest = hr.hasher.digest();
    // Nothing may follow.
    let mut extra = [0u8; 1];
    if hr.inner.read(&mut extra)? != 0 {
        return Err(StorageError::Truncated);
    }
    if digest != u64_at(80) {
        return Err(StorageError::Checksum("payload"));
    }
    let points_vec: Vec<[Real; 3]> = point_values
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    if node_point.iter().any(|&p| p as usize >= points) {
        return Err(corrupt("node point index out of range"));
    }
    if node_configs.iter().any(|v| !v.is_finite()) || point_values.iter().any(|v| !v.is_finite()) {
        return Err(corrupt("non-finite coordinates"));
    }
    let edges_vec: Vec<(u32, u32, f32)> = edge_words
        .chunks_exact(3)
        .map(|c| (c[0], c[1], f32::from_bits(c[2])))
        .collect();
    if edges_vec
        .iter()
        .any(|&(a, b, w)| a as usize >= nodes || b as usize >= nodes || w.is_nan() || w <= 0.0)
    {
        return Err(corrupt("edge out of range"));
    }
    let tables =
        AllPairs::from_raw(nodes, dist, next).map_err(|e| StorageError::Corrupt(e.to_string()))?;
    let w = &stats_words;
    let f = |i: usize| f64::from_bits(w[i]);
    let stats = BuildStats {
        points: w[0] as usize,
        nodes: w[1] as usize,
        candidate_edges: w[2] as usize,
        kept_edges: w[3] as usize,
        self_motion_edges: w[4] as usize,
        components: w[5] as usize,
        largest_component: w[6] as usize,
        table_bytes: w[7] as usize,
        duplicate_points: w[8] as usize,
        flat_fallback: w[9] != 0,
        engine: crate::all_pairs::Engine::name_of_code(w[10] as u8),
        sample_attempts: w[11],
        timing_ms: StageTimes {
            sampling: f(12),
            delaunay: f(13),
            continuation: f(14),
            edges: f(15),
            scene: f(22),
            tables: f(16),
            total: f(17),
        },
        sampled_nodes: w[18] as usize,
        joint_layer_edges: w[19] as usize,
        blocked_nodes: w[20] as usize,
        blocked_edges: w[21] as usize,
    };
    let graph = crate::all_pairs::Graph::from_edges(nodes, &edges_vec)
        .map_err(|e| StorageError::Corrupt(e.to_string()))?;
    Ok((
        Roadmap {
            dof,
            points: points_vec,
            node_point,
            node_sheet,
            node_configs,
            edges: edges_vec,
            graph,
            tables: Some(tables),
            lazy: Default::default(),
            stats,
        },
        hash,
    ))
}

le_codec!(to_le_bytes_u64, read_u64s, u64);

/// Writes `roadmap` to `path` atomically: a temporary file in the same directory, synced,
/// renamed over `path`, and the directory synced. A crash leaves either the old file or
/// the new one, never a torn one (and a torn temporary is never read: its name differs).
///
/// # Errors
/// I/O errors (full disk, read-only directory, ...).
pub fn save_atomic(path: &Path, roadmap: &Roadmap, hash: &[u8; 32]) -> io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("roadmap");
    // Unique per call: two writes of one path (a scene deleted and rebuilt while its
    // first write runs) must not share, truncate or rename each other's temporary file.
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.tmp-{}-{n}", std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = io::BufWriter::with_capacity(1 << 20, file);
        write(roadmap, hash, &mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)?;
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Reads the roadmap stored at `path` (see [`read`]).
///
/// # Errors
/// [`StorageError`].
pub fn load(path: &Path, expected: Option<&[u8; 32]>) -> Result<(Roadmap, [u8; 32]), StorageError> {
    let file = std::fs::File::open(path)?;
    if file.metadata()?.len() < HEADER_LEN as u64 {
        return Err(StorageError::Truncated);
    }
    let mut r = io::BufReader::with_capacity(1 << 16, file);
    read(&mut r, expected)
}
