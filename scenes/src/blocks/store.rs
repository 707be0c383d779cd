//! A block set on disk: every block stored once as a file, read back with real I/O.
//!
//! [`BlockStore::open`] writes the blocks of a [`BlockSet`] under a directory named by a digest
//! of the whole set's encoding, keeping the files that are already there and valid, and
//! [`BlockStore::read`] reads one block back after asking the OS to drop the file's cached
//! pages, so that the read comes from the disk.
//!
//! # File format
//!
//! One file per block, named `b{id}.blk`. Header fields are little-endian; the payload arrays
//! are the in-memory layout of their `Pod` types (little-endian on every target this harness
//! runs on; a target that lays them out otherwise computes other digests, so it gets its own
//! directory rather than misreading another's files).
//!
//! | offset | bytes | field |
//! |-------:|------:|-------|
//! | 0 | 8 | magic [`MAGIC`] |
//! | 8 | 4 | format version [`VERSION`] |
//! | 12 | 4 | block id |
//! | 16 | 4 | triangle count `t` |
//! | 20 | 4 | BVH node count `n` |
//! | 24 | 4 | flags: bit 0 is the BVH's `uses_spatial_splits`; other bits zero |
//! | 28 | 4 | reserved, zero |
//! | 32 | 32 | the block's `bounds` ([`Aabb`]: `min`, `max` as `Vec3A`) |
//! | 64 | 32 | the BVH's `total_aabb` |
//! | 96 | 48 `t` | triangles ([`Triangle`]) in BVH leaf order |
//! | | 4 `t` | `material_ids` (u32) |
//! | | 4 `t` | `scene_triangles` (u32) |
//! | | 80 `n` | BVH nodes ([`CwBvhNode`]) |
//! | | 16 | the first 16 bytes of the SHA-256 of everything before |
//!
//! A file is thus [`SceneBlock::byte_size`] plus 112 bytes.

use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use bytemuck::Pod;
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::triangle::Triangle;
use sha2::{Digest as _, Sha256};

use super::{BlockId, BlockSet, IntersectionTriangles, SceneBlock};
use crate::error::SceneError;

/// The first 8 bytes of every block file.
pub const MAGIC: [u8; 8] = *b"OOCBLK\0\x01";

/// The format version this code writes and reads.
pub const VERSION: u32 = 1;

/// Bytes of the fixed header.
const HEADER_BYTES: usize = 96;

/// Bytes of the trailing digest.
const DIGEST_BYTES: usize = 16;

/// Header flag: the BVH uses spatial splits.
const FLAG_SPATIAL_SPLITS: u32 = 1;

/// Extension of block files.
const BLOCK_EXTENSION: &str = "blk";

/// Suffix of temporary files, written next to the final name and renamed over it.
const TEMPORARY_SUFFIX: &str = ".tmp";

const _: () = assert!(size_of::<Triangle>() == 48);
const _: () = assert!(size_of::<CwBvhNode>() == 80);
const _: () = assert!(size_of::<Aabb>() == 32);

/// The truncated SHA-256 that ends a block file.
type Digest16 = [u8; DIGEST_BYTES];

/// Blocks of one block set, each stored once as a file.
#[derive(Debug)]
pub struct BlockStore {
    /// The store's directory.
    dir: PathBuf,
    /// The file of each block, by block index.
    paths: Vec<PathBuf>,
    /// The length of each block's file.
    bytes: Vec<u64>,
    /// The digest each block's file ends with.
    digests: Vec<Digest16>,
}

/// What opening a store did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct StoreReport {
    /// Block files that were there and valid, kept as they were.
    pub kept: usize,
    /// Block files that were missing, written.
    pub written: usize,
    /// Block files that were there but did not validate (truncated, corrupt, another format
    /// version), written anew.
    pub replaced: usize,
    /// Temporary files left by writers that are gone (killed), removed.
    pub stale_temporaries: usize,
}

impl BlockStore {
    /// Opens (creating as needed) the store of `set` under `root`: a subdirectory named by a
    /// digest of the whole set's encoding (so different scenes, block counts or subdivisions
    /// never share files). Every block whose file is there and validates against the block's
    /// own encoding (length and digest) is kept; a missing one is written; one that does not
    /// validate (truncated, corrupt, another format version) is replaced. Writes go to a
    /// temporary file in the same directory, are synced, then renamed over the final name, and
    /// the directory is synced: a kill at any moment leaves each final name either absent, or
    /// an old valid file, or a new whole file. Temporaries left by killed runs are removed
    /// (counted in [`StoreReport::stale_temporaries`]).
    ///
    /// Temporaries whose writer (named by the pid in the file name) still runs are left alone
    /// (on Linux, where that can be asked), so runs that share a store do not break each other's
    /// writes; two writers of one block rename whole, equal files.
    pub fn open(root: &Path, set: &BlockSet) -> Result<(Self, StoreReport), SceneError> {
        // One opening at a time in this process: its own temporaries are then stale.
        let _one = OPENING
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let digests: Vec<Digest16> = set.blocks.iter().map(block_digest).collect();
        let bytes: Vec<u64> = set.blocks.iter().map(file_len).collect();
        let dir = root.join(format!("set-{}", hex(&set_digest(&bytes, &digests))));
        let created = !dir.is_dir();
        std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
        if created {
            sync_dir(root)?;
        }
        let mut report = StoreReport {
            stale_temporaries: remove_temporaries(&dir)?,
            ..StoreReport::default()
        };
        let paths: Vec<PathBuf> = set.blocks.iter().map(|b| block_path(&dir, b.id)).collect();
        for (i, block) in set.blocks.iter().enumerate() {
            debug_assert_eq!(block.id.index(), i, "blocks[i].id == BlockId(i)");
            let path = &paths[i];
            match std::fs::metadata(path) {
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    write_atomically(path, &encode(block))?;
                    report.written += 1;
                }
                Err(e) => return Err(io(path, e)),
                Ok(meta) => {
                    if meta.is_file()
                        && meta.len() == bytes[i]
                        && file_digest(path)? == Some(digests[i])
                    {
                        report.kept += 1;
                    } else {
                        write_atomically(path, &encode(block))?;
                        report.replaced += 1;
                    }
                }
            }
        }
        if report.written + report.replaced + report.stale_temporaries > 0 {
            sync_dir(&dir)?;
        }
        let store = Self {
            dir,
            paths,
            bytes,
            digests,
        };
        Ok((store, report))
    }

    /// The store's directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The file of block `id`.
    pub fn path(&self, id: BlockId) -> &Path {
        &self.paths[id.index()]
    }

    /// Bytes of block `id`'s file.
    pub fn file_bytes(&self, id: BlockId) -> u64 {
        self.bytes[id.index()]
    }

    /// Reads block `id` from its file with real I/O: the file's cached pages are dropped first
    /// where the OS allows (posix_fadvise DONTNEED on Linux), so the read comes from the disk;
    /// checks header, length and checksum; decodes. The block carries `uid` (the caller's;
    /// blocks are keyed by uid in GPU caches). A file that fails its check is an error naming
    /// the file and what is wrong ([`SceneError::Malformed`]), never a wrong block: besides its
    /// own checks, the file must hold block `id` and be the one this store wrote for it.
    pub fn read(&self, id: BlockId, uid: u64) -> Result<SceneBlock, SceneError> {
        let path = self.path(id);
        let mut file = File::open(path).map_err(|e| io(path, e))?;
        drop_cached_pages(&file);
        let mut bytes = Vec::with_capacity(self.file_bytes(id) as usize);
        file.read_to_end(&mut bytes).map_err(|e| io(path, e))?;
        let block = decode(&bytes, uid, path)?;
        if block.id != id {
            return Err(malformed(
                path,
                format!(
                    "block id mismatch: the file holds block {}, not {id}",
                    block.id
                ),
            ));
        }
        let digest = &bytes[bytes.len() - DIGEST_BYTES..];
        if digest != self.digests[id.index()] {
            return Err(malformed(
                path,
                format!(
                    "a valid block file but not this block set's block {id}: digest {}, expected {}",
                    hex(digest),
                    hex(&self.digests[id.index()])
                ),
            ));
        }
        Ok(block)
    }
}

/// Encodes a block as its file's bytes.
///
/// # Panics
///
/// If the block's BVH has a primitive index table or exact node bounds, which the format does
/// not hold ([`SceneBlock::build`] folds the first into the triangle order and never builds the
/// second).
pub fn encode(block: &SceneBlock) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(file_len(block) as usize);
    body_parts(block, |part| bytes.extend_from_slice(part));
    let digest = digest_of(&bytes);
    bytes.extend_from_slice(&digest);
    bytes
}

/// Decodes a file's bytes (checked: magic, version, length against the header's counts, and
/// the trailing digest) into a block with `uid`. `path` names the file in errors.
pub fn decode(bytes: &[u8], uid: u64, path: &Path) -> Result<SceneBlock, SceneError> {
    let header = check(bytes, path)?;
    let mut at = HEADER_BYTES;
    let mut take = |len: usize| {
        let part = &bytes[at..at + len];
        at += len;
        part
    };
    let t = header.triangles;
    let triangles: Vec<Triangle> = pod_vec(take(t * size_of::<Triangle>()));
    let material_ids: Vec<u32> = pod_vec(take(t * size_of::<u32>()));
    let scene_triangles: Vec<u32> = pod_vec(take(t * size_of::<u32>()));
    let nodes: Vec<CwBvhNode> = pod_vec(take(header.nodes * size_of::<CwBvhNode>()));
    Ok(SceneBlock {
        id: header.id,
        uid,
        bounds: header.bounds,
        intersection: IntersectionTriangles::new(&triangles),
        triangles,
        material_ids,
        scene_triangles,
        bvh: CwBvh {
            nodes,
            primitive_indices: Vec::new(),
            total_aabb: header.total_aabb,
            exact_node_aabbs: None,
            uses_spatial_splits: header.uses_spatial_splits,
        },
    })
}

/// Asks the OS to drop a file's cached pages; returns whether it could. Only clean pages are
/// dropped: a file just written must be synced first.
#[cfg(target_os = "linux")]
pub fn drop_cached_pages(file: &File) -> bool {
    use std::os::fd::AsRawFd;
    // SAFETY: posix_fadvise reads only its arguments; the descriptor is open for the call.
    unsafe { libc::posix_fadvise(file.as_raw_fd(), 0, 0, libc::POSIX_FADV_DONTNEED) == 0 }
}

/// Asks the OS to drop a file's cached pages; returns whether it could. No portable way
/// outside Linux: this returns false and a read may come from the cache.
#[cfg(not(target_os = "linux"))]
pub fn drop_cached_pages(_file: &File) -> bool {
    false
}

/// The header fields a checked file gives.
struct Header {
    id: BlockId,
    triangles: usize,
    nodes: usize,
    uses_spatial_splits: bool,
    bounds: Aabb,
    total_aabb: Aabb,
}

/// Checks a file's magic, version, flags, length and digest; returns its header.
fn check(bytes: &[u8], path: &Path) -> Result<Header, SceneError> {
    let bad = |message: String| malformed(path, message);
    let minimum = HEADER_BYTES + DIGEST_BYTES;
    if bytes.len() < minimum {
        return Err(bad(format!(
            "length {} bytes, shorter than the {minimum} bytes of header and digest (truncated)",
            bytes.len()
        )));
    }
    let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
    if bytes[..8] != MAGIC {
        return Err(bad(format!(
            "bad magic {:?}, not a block file (expected {:?})",
            String::from_utf8_lossy(&bytes[..8]),
            String::from_utf8_lossy(&MAGIC)
        )));
    }
    let version = u32_at(8);
    if version != VERSION {
        return Err(bad(format!("format version {version}, not {VERSION}")));
    }
    let (triangles, nodes) = (u32_at(16) as u64, u32_at(20) as u64);
    let expected = HEADER_BYTES as u64
        + triangles * (size_of::<Triangle>() + 2 * size_of::<u32>()) as u64
        + nodes * size_of::<CwBvhNode>() as u64
        + DIGEST_BYTES as u64;
    if bytes.len() as u64 != expected {
        return Err(bad(format!(
            "length {} bytes, but the header's {triangles} triangles and {nodes} nodes make \
             {expected} (truncated or corrupt)",
            bytes.len()
        )));
    }
    let (body, stored) = bytes.split_at(bytes.len() - DIGEST_BYTES);
    let computed = digest_of(body);
    if computed != stored {
        return Err(bad(format!(
            "digest mismatch: the content hashes to {}, the file says {} (corrupt)",
            hex(&computed),
            hex(stored)
        )));
    }
    let flags = u32_at(24);
    if flags & !FLAG_SPATIAL_SPLITS != 0 || u32_at(28) != 0 {
        return Err(bad(format!(
            "unknown header flags {flags:#x} or reserved field {:#x}",
            u32_at(28)
        )));
    }
    Ok(Header {
        id: BlockId(u32_at(12)),
        triangles: triangles as usize,
        nodes: nodes as usize,
        uses_spatial_splits: flags & FLAG_SPATIAL_SPLITS != 0,
        bounds: bytemuck::pod_read_unaligned(&bytes[32..64]),
        total_aabb: bytemuck::pod_read_unaligned(&bytes[64..96]),
    })
}

/// Hands `sink` the header and payload of a block's file (all but the digest), in order.
fn body_parts(block: &SceneBlock, mut sink: impl FnMut(&[u8])) {
    assert!(
        block.bvh.primitive_indices.is_empty() && block.bvh.exact_node_aabbs.is_none(),
        "{}: block files hold no primitive index table or exact node bounds",
        block.id
    );
    let count = |n: usize| u32::try_from(n).expect("a block's counts fit in u32");
    let triangles = count(block.triangles.len());
    assert!(
        block.material_ids.len() == block.triangles.len()
            && block.scene_triangles.len() == block.triangles.len(),
        "{}: one material id and scene triangle per triangle",
        block.id
    );
    let flags = if block.bvh.uses_spatial_splits {
        FLAG_SPATIAL_SPLITS
    } else {
        0
    };
    let mut header = Vec::with_capacity(HEADER_BYTES);
    header.extend_from_slice(&MAGIC);
    for field in [
        VERSION,
        block.id.0,
        triangles,
        count(block.bvh.nodes.len()),
        flags,
        0,
    ] {
        header.extend_from_slice(&field.to_le_bytes());
    }
    header.extend_from_slice(bytemuck::bytes_of(&block.bounds));
    header.extend_from_slice(bytemuck::bytes_of(&block.bvh.total_aabb));
    debug_assert_eq!(header.len(), HEADER_BYTES);
    sink(&header);
    sink(bytemuck::cast_slice(&block.triangles));
    sink(bytemuck::cast_slice(&block.material_ids));
    sink(bytemuck::cast_slice(&block.scene_triangles));
    sink(bytemuck::cast_slice(&block.bvh.nodes));
}

/// The digest a block's file ends with, computed without building the file.
fn block_digest(block: &SceneBlock) -> Digest16 {
    let mut hasher = Sha256::new();
    body_parts(block, |part| hasher.update(part));
    truncate(hasher.finalize().as_slice())
}

/// The truncated SHA-256 of `bytes`.
fn digest_of(bytes: &[u8]) -> Digest16 {
    truncate(Sha256::digest(bytes).as_slice())
}

/// The first [`DIGEST_BYTES`] of a SHA-256.
fn truncate(sha: &[u8]) -> Digest16 {
    sha[..DIGEST_BYTES]
        .try_into()
        .expect("SHA-256 has 32 bytes")
}

/// The length of a block's file.
fn file_len(block: &SceneBlock) -> u64 {
    block.byte_size() + (HEADER_BYTES + DIGEST_BYTES) as u64
}

/// The digest of a whole set's encoding: the format version and every block file's length and
/// digest, in order.
fn set_digest(bytes: &[u64], digests: &[Digest16]) -> Digest16 {
    let mut hasher = Sha256::new();
    hasher.update(MAGIC);
    hasher.update(VERSION.to_le_bytes());
    hasher.update((digests.len() as u64).to_le_bytes());
    for (len, digest) in bytes.iter().zip(digests) {
        hasher.update(len.to_le_bytes());
        hasher.update(digest);
    }
    truncate(hasher.finalize().as_slice())
}

/// The file of block `id` in `dir`.
fn block_path(dir: &Path, id: BlockId) -> PathBuf {
    dir.join(format!("{id}.{BLOCK_EXTENSION}"))
}

/// Creates the temporary that process `pid` writes `path` through, next to it: named by the
/// final name and the writer's pid, then random characters (`b3.blk.<pid>.<random>.tmp`), and
/// created anew (never an existing file opened), with the mode a plain create gives (0666 less
/// the umask on Unix). It is removed when dropped unless persisted.
fn create_temporary(path: &Path, pid: u32) -> std::io::Result<tempfile::NamedTempFile> {
    let mut prefix = path.file_name().expect("a block file's name").to_owned();
    prefix.push(format!(".{pid}."));
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(TEMPORARY_SUFFIX);
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    builder.tempfile_in(path.parent().expect("a block file's directory"))
}

/// Whether a directory entry's name is a temporary's ([`create_temporary`]).
fn is_temporary(name: &std::ffi::OsStr) -> bool {
    name.to_str().is_some_and(|name| {
        name.ends_with(TEMPORARY_SUFFIX) && name.contains(&format!(".{BLOCK_EXTENSION}."))
    })
}

/// Removes the temporaries in `dir`; returns how many.
fn remove_temporaries(dir: &Path) -> Result<usize, SceneError> {
    let mut removed = 0;
    for entry in std::fs::read_dir(dir).map_err(|e| io(dir, e))? {
        let entry = entry.map_err(|e| io(dir, e))?;
        let name = entry.file_name();
        if is_temporary(&name) && !writer_alive(&name) {
            let path = entry.path();
            match std::fs::remove_file(&path) {
                Ok(()) => removed += 1,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(io(&path, e)),
            }
        }
    }
    Ok(removed)
}

/// Held while a store opens: threads of one process share its pid in temporaries' names.
static OPENING: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Whether the process that names a temporary (`b3.blk.<pid>.<random>.tmp`, or
/// `b3.blk.<pid>.tmp` as earlier versions named them) still runs, and so may be writing it:
/// another live run on the same store. No thread of this process writes while one opens a
/// store ([`OPENING`]), so its own temporaries are stale.
fn writer_alive(name: &std::ffi::OsStr) -> bool {
    let pid = name.to_str().and_then(|n| {
        let (_, rest) = n
            .strip_suffix(TEMPORARY_SUFFIX)?
            .split_once(&format!(".{BLOCK_EXTENSION}."))?;
        rest.split('.').next()?.parse::<u32>().ok()
    });
    match pid {
        Some(pid) if pid != std::process::id() => process_alive(pid),
        _ => false,
    }
}

/// Whether process `pid` exists (signal 0 checks without sending).
#[cfg(target_os = "linux")]
fn process_alive(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    if pid <= 0 {
        return false;
    }
    // SAFETY: kill with signal 0 sends nothing; it only checks that the process exists.
    let result = unsafe { libc::kill(pid, 0) };
    result == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// Elsewhere no writer is known to be alive: a temporary is taken as stale.
#[cfg(not(target_os = "linux"))]
fn process_alive(_pid: u32) -> bool {
    false
}

/// Writes `bytes` to a synced temporary next to `path` ([`create_temporary`], removed if the
/// write fails) and renames it over `path` (the caller syncs the directory).
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), SceneError> {
    let mut temporary = create_temporary(path, std::process::id()).map_err(|e| io(path, e))?;
    temporary
        .write_all(bytes)
        .and_then(|()| temporary.as_file().sync_all())
        .map_err(|e| io(temporary.path(), e))?;
    temporary.persist(path).map_err(|e| io(path, e.error))?;
    Ok(())
}

/// The digest a file's content hashes to, if its trailing digest says the same; None otherwise.
fn file_digest(path: &Path) -> Result<Option<Digest16>, SceneError> {
    let bytes = std::fs::read(path).map_err(|e| io(path, e))?;
    if bytes.len() < DIGEST_BYTES {
        return Ok(None);
    }
    let (body, stored) = bytes.split_at(bytes.len() - DIGEST_BYTES);
    let computed = digest_of(body);
    Ok((computed == stored).then_some(computed))
}

/// Syncs a directory, so that the names created, renamed or removed in it last. Directories
/// cannot be opened as files outside Unix; there, this does nothing.
fn sync_dir(dir: &Path) -> Result<(), SceneError> {
    if cfg!(unix) {
        File::open(dir)
            .and_then(|d| d.sync_all())
            .map_err(|e| io(dir, e))?;
    }
    Ok(())
}

/// Copies unaligned file bytes into an aligned vector of `T` (`bytes` is a whole number of `T`).
fn pod_vec<T: Pod>(bytes: &[u8]) -> Vec<T> {
    let mut out = vec![T::zeroed(); bytes.len() / size_of::<T>()];
    bytemuck::cast_slice_mut(&mut out).copy_from_slice(bytes);
    out
}

/// Lower-case hexadecimal.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// An I/O error about `path`.
fn io(path: &Path, source: std::io::Error) -> SceneError {
    SceneError::Io {
        path: path.to_owned(),
        source,
    }
}

/// Bad content in `path`.
fn malformed(path: &Path, message: String) -> SceneError {
    SceneError::Malformed {
        path: path.to_owned(),
        message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocks::Subdivision;
    use crate::cornell::cornell;

    fn set(count: usize) -> BlockSet {
        BlockSet::build(&cornell(), count, Subdivision::KdTree).expect("cornell cuts")
    }

    /// Every field but `uid` equal.
    fn assert_same(a: &SceneBlock, b: &SceneBlock) {
        assert_eq!(a.id, b.id);
        assert_eq!(a.bounds, b.bounds);
        assert_eq!(
            bytemuck::cast_slice::<Triangle, u8>(&a.triangles),
            bytemuck::cast_slice::<Triangle, u8>(&b.triangles),
            "{}: triangles",
            a.id
        );
        assert_eq!(a.material_ids, b.material_ids);
        assert_eq!(a.scene_triangles, b.scene_triangles);
        assert_eq!(a.bvh.nodes, b.bvh.nodes, "{}: BVH nodes", a.id);
        assert_eq!(a.bvh.primitive_indices, b.bvh.primitive_indices);
        assert_eq!(a.bvh.total_aabb, b.bvh.total_aabb);
        assert_eq!(a.bvh.exact_node_aabbs, b.bvh.exact_node_aabbs);
        assert_eq!(a.bvh.uses_spatial_splits, b.bvh.uses_spatial_splits);
    }

    fn malformed_message(result: Result<SceneBlock, SceneError>) -> String {
        match result {
            Err(SceneError::Malformed { message, .. }) => message,
            Err(e) => panic!("expected Malformed, got {e}"),
            Ok(b) => panic!("expected Malformed, got block {}", b.id),
        }
    }

    #[test]
    fn encode_decode_round_trip_keeps_every_field() {
        let set = set(4);
        assert_eq!(set.blocks.len(), 4);
        for block in &set.blocks {
            let bytes = encode(block);
            assert_eq!(bytes.len() as u64, file_len(block));
            assert_eq!(bytes[..8], MAGIC);
            let back = decode(&bytes, 1234, Path::new("mem")).expect("decodes");
            assert_eq!(back.uid, 1234);
            assert_same(block, &back);
        }
    }

    #[test]
    fn decode_names_bad_magic_version_and_length() {
        let set = set(2);
        let bytes = encode(&set.blocks[0]);
        let message = |bytes: &[u8]| malformed_message(decode(bytes, 0, Path::new("mem")));

        let mut wrong = bytes.clone();
        wrong[0] = b'X';
        assert!(message(&wrong).contains("bad magic"));

        let mut wrong = bytes.clone();
        wrong[8..12].copy_from_slice(&7u32.to_le_bytes());
        assert!(message(&wrong).contains("format version 7, not 1"));

        assert!(message(&bytes[..bytes.len() - 1]).contains("length"));
        assert!(message(&bytes[..10]).contains("truncated"));
    }

    #[test]
    fn second_open_keeps_every_block_and_reads_them_back() {
        let root = tempfile::tempdir().unwrap();
        let set = set(4);
        let (store, report) = BlockStore::open(root.path(), &set).unwrap();
        let n = set.blocks.len();
        assert_eq!(
            report,
            StoreReport {
                written: n,
                ..StoreReport::default()
            }
        );
        let (again, report) = BlockStore::open(root.path(), &set).unwrap();
        assert_eq!(
            report,
            StoreReport {
                kept: n,
                ..StoreReport::default()
            }
        );
        assert_eq!(store.dir(), again.dir());
        for block in &set.blocks {
            let path = again.path(block.id);
            assert_eq!(path.parent(), Some(again.dir()));
            assert_eq!(
                std::fs::metadata(path).unwrap().len(),
                again.file_bytes(block.id)
            );
            assert_eq!(again.file_bytes(block.id), block.byte_size() + 112);
            let back = again.read(block.id, 77 + block.uid).unwrap();
            assert_eq!(back.uid, 77 + block.uid);
            assert_same(block, &back);
        }
    }

    #[test]
    fn reopening_replaces_truncated_and_corrupt_files_and_removes_temporaries() {
        let root = tempfile::tempdir().unwrap();
        let set = set(4);
        let (store, _) = BlockStore::open(root.path(), &set).unwrap();
        let (truncated, flipped) = (BlockId(1), BlockId(2));

        let path = store.path(truncated);
        let half = store.file_bytes(truncated) / 2;
        File::options()
            .write(true)
            .open(path)
            .unwrap()
            .set_len(half)
            .unwrap();

        let path = store.path(flipped);
        let mut bytes = std::fs::read(path).unwrap();
        bytes[HEADER_BYTES + 5] ^= 0x40;
        std::fs::write(path, &bytes).unwrap();

        // A killed writer (another process) leaves its temporary, half written, next to the
        // final name.
        // A pid above Linux's largest: no process can have it, so its writer is gone.
        let mut stale = create_temporary(store.path(BlockId(3)), 0x7fff_fff0).unwrap();
        stale.write_all(&encode(&set.blocks[3])[..100]).unwrap();
        let stale = stale.into_temp_path().keep().unwrap();

        let message = malformed_message(store.read(truncated, 0));
        assert!(message.contains("length"), "{message}");
        let message = malformed_message(store.read(flipped, 0));
        assert!(message.contains("digest mismatch"), "{message}");

        let (store, report) = BlockStore::open(root.path(), &set).unwrap();
        assert_eq!(
            report,
            StoreReport {
                kept: set.blocks.len() - 2,
                written: 0,
                replaced: 2,
                stale_temporaries: 1,
            }
        );
        assert!(!stale.exists());
        for block in &set.blocks {
            assert_same(block, &store.read(block.id, block.uid).unwrap());
        }
    }

    #[test]
    fn read_refuses_another_blocks_valid_file() {
        let root = tempfile::tempdir().unwrap();
        let set = set(4);
        let (store, _) = BlockStore::open(root.path(), &set).unwrap();
        std::fs::copy(store.path(BlockId(0)), store.path(BlockId(1))).unwrap();
        let message = malformed_message(store.read(BlockId(1), 0));
        assert!(message.contains("block id mismatch"), "{message}");
    }

    #[test]
    fn different_block_sets_get_different_directories() {
        let root = tempfile::tempdir().unwrap();
        let (two, _) = BlockStore::open(root.path(), &set(2)).unwrap();
        let (four, _) = BlockStore::open(root.path(), &set(4)).unwrap();
        assert_ne!(two.dir(), four.dir());
        assert_eq!(two.dir().parent(), Some(root.path()));
        assert_eq!(four.dir().parent(), Some(root.path()));
    }

    #[test]
    fn a_rebuilt_set_finds_its_files() {
        let root = tempfile::tempdir().unwrap();
        let (first, _) = BlockStore::open(root.path(), &set(4)).unwrap();
        let (second, report) = BlockStore::open(root.path(), &set(4)).unwrap();
        assert_eq!(first.dir(), second.dir());
        assert_eq!(report.kept, 4);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn opening_leaves_live_writers_temporaries_and_removes_dead_ones_of_either_naming() {
        let root = tempfile::tempdir().unwrap();
        let set = set(2);
        let (store, _) = BlockStore::open(root.path(), &set).unwrap();
        let path = store.path(BlockId(0));
        // Process 1 (init) always runs: its temporary may be a live write.
        let live = create_temporary(path, 1)
            .unwrap()
            .into_temp_path()
            .keep()
            .unwrap();
        // The name earlier versions gave a temporary, of a writer that is gone.
        let old = store
            .dir()
            .join(format!("b0.blk.{}{TEMPORARY_SUFFIX}", 0x7fff_fff0));
        std::fs::write(&old, b"half").unwrap();
        let (_, report) = BlockStore::open(root.path(), &set).unwrap();
        assert_eq!(
            report,
            StoreReport {
                kept: set.blocks.len(),
                stale_temporaries: 1,
                ..StoreReport::default()
            }
        );
        assert!(live.exists() && !old.exists());
    }
}
