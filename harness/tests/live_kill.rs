//! Killing `harness run --mode live` leaves nothing corrupted.
//!
//! A live run stores every SceneData block once as a file under `--block-dir` (in `set-<digest>/`,
//! each `b<id>.blk` written to a temporary, synced, renamed), then reads the files back during the
//! frame. These tests kill such a run with SIGKILL at chosen moments (as the first file of the
//! store appears, halfway through the store, and mid-frame) and check that
//!
//! - no summary was written by a killed run;
//! - every file under a final name is whole: opening the store in-process (the same scene and
//!   block set, so the same directory) replaces none, removes exactly the temporaries the kill
//!   left, and every block then reads back equal to the set's own encoding;
//! - the next run, started on what the kill left, finishes and renders the simulated image;
//!
//! and that a run does not trust a partly written or corrupted file (truncated, garbage appended,
//! one byte flipped): it replaces it, renders the same image, and leaves all files valid.
//!
//! A kill that lands after the run has finished is not a failure (the invariants still hold);
//! each test prints how many of its kills landed mid-run and where.

#![cfg(unix)]

use std::os::unix::process::ExitStatusExt as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

use scenes::blocks::store::{BlockStore, StoreReport, encode};
use scenes::catalog::{SceneOptions, load_scene};
use scenes::{BlockSet, Subdivision};

/// The scene and block count of every run (the CLI's other scene defaults: seed 1, kdtree).
const SCENE: &str = "atrium";
const TRIANGLES: usize = 200_000;
const BLOCKS: usize = 32;
/// `--scene-seed`'s default in `harness run`.
const SCENE_SEED: u64 = 1;

/// Arguments of `harness run` in `mode`, with blocks under `block_dir` (live) and the summary at
/// `summary`.
fn run_args(mode: &str, block_dir: Option<&Path>, summary: &Path) -> Vec<String> {
    let mut args: Vec<String> = [
        "run",
        "--mode",
        mode,
        "--scene",
        SCENE,
        "--triangles",
        &TRIANGLES.to_string(),
        "--blocks",
        &BLOCKS.to_string(),
        "--platform",
        "local",
        "--composition",
        "2cpu",
        "--scheduler",
        "work-queue",
        "--width",
        "64",
        "--height",
        "64",
        "--spp",
        "2",
        "--main-memory-blocks",
        "4",
        "--summary",
        summary.to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if let Some(dir) = block_dir {
        args.extend(["--block-dir".into(), dir.to_str().unwrap().into()]);
    }
    args
}

fn spawn(args: &[String]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("harness starts")
}

/// Runs `harness` to completion; asserts exit 0; returns the summary's `image_hash`.
fn run_to_completion(args: &[String], summary: &Path) -> String {
    let output = spawn(args).wait_with_output().expect("harness runs");
    assert!(
        output.status.success(),
        "harness {}: {}; stderr:\n{}",
        args.join(" "),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    image_hash(summary)
}

fn image_hash(summary: &Path) -> String {
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(summary).expect("summary written"))
            .expect("summary is JSON");
    json["image_hash"]
        .as_str()
        .expect("summary has image_hash")
        .to_owned()
}

/// What a block directory holds: the set directories, and in the (single) one, the block files
/// and temporaries.
#[derive(Debug, Default, Clone)]
struct Listing {
    set_dirs: Vec<PathBuf>,
    blk: usize,
    tmp: usize,
}

fn list(root: &Path) -> Listing {
    let mut listing = Listing::default();
    let Ok(entries) = std::fs::read_dir(root) else {
        return listing;
    };
    for entry in entries.flatten() {
        if entry.file_name().to_string_lossy().starts_with("set-") {
            listing.set_dirs.push(entry.path());
        }
    }
    if let [dir] = listing.set_dirs.as_slice() {
        for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.ends_with(".tmp") {
                listing.tmp += 1;
            } else if name.ends_with(".blk") {
                listing.blk += 1;
            }
        }
    }
    listing
}

/// Where a kill landed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Landed {
    /// Killed while the process ran.
    MidRun,
    /// The process had exited (successfully) before the signal.
    AfterFinish,
}

/// Starts a live run and SIGKILLs it once `when` holds of the block directory's listing (polled
/// every millisecond), then `delay` later. Returns where the kill landed, the listing at the
/// kill, and the wait.
fn kill_when(
    args: &[String],
    root: &Path,
    when: impl Fn(&Listing) -> bool,
    delay: Duration,
) -> (Landed, Listing, Duration) {
    let start = Instant::now();
    let mut child = spawn(args);
    let seen = loop {
        if child.try_wait().expect("try_wait").is_some() {
            break list(root);
        }
        let listing = list(root);
        if when(&listing) {
            std::thread::sleep(delay);
            break listing;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the condition never held: {listing:?}"
        );
        std::thread::sleep(Duration::from_millis(1));
    };
    // Ok even where the child has exited and not been waited for (the signal reaches a zombie).
    let _ = child.kill();
    let waited = start.elapsed();
    let output: Output = child.wait_with_output().expect("wait");
    let landed = classify(output.status, &output.stderr);
    (landed, seen, waited)
}

fn classify(status: ExitStatus, stderr: &[u8]) -> Landed {
    if status.signal() == Some(9) {
        Landed::MidRun
    } else {
        assert!(
            status.success(),
            "a run that was not killed failed: {status}; stderr:\n{}",
            String::from_utf8_lossy(stderr)
        );
        Landed::AfterFinish
    }
}

/// The scene and block set the CLI builds from [`run_args`].
fn block_set() -> BlockSet {
    let options = SceneOptions {
        triangles: Some(TRIANGLES),
        scene_seed: SCENE_SEED,
        kitchen: None,
    };
    let scene = load_scene(SCENE, &options).expect("atrium loads");
    BlockSet::build(&scene, BLOCKS, Subdivision::KdTree).expect("atrium cuts")
}

/// Copies the set directory of `root` to a fresh root and opens the store there, so that what
/// a kill left is checked without repairing the original (the next run starts from it).
/// Asserts: the store's directory is the one the CLI used (same digest); no file under a final
/// name needed replacing; exactly the temporaries seen were removed; every block reads back
/// equal to the set's own encoding.
fn check_killed_store(root: &Path, set: &BlockSet, seen: &Listing) -> StoreReport {
    let listing = list(root);
    let [set_dir] = listing.set_dirs.as_slice() else {
        panic!("one set directory in {}: {listing:?}", root.display());
    };
    let copy = tempfile::tempdir().unwrap();
    let copied = copy.path().join(set_dir.file_name().unwrap());
    std::fs::create_dir(&copied).unwrap();
    for entry in std::fs::read_dir(set_dir).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), copied.join(entry.file_name())).unwrap();
    }
    let (store, report) = BlockStore::open(copy.path(), set).expect("the store opens");
    assert_eq!(
        store.dir(),
        copied,
        "the in-process block set is the CLI's (same set digest)"
    );
    assert_eq!(
        report.replaced, 0,
        "a file under its final name was partial: {report:?} (at the kill: {seen:?})"
    );
    assert_eq!(report.kept, listing.blk, "{report:?}, {listing:?}");
    assert_eq!(
        report.written,
        BLOCKS - listing.blk,
        "{report:?}, {listing:?}"
    );
    assert_eq!(
        report.stale_temporaries, listing.tmp,
        "{report:?}, {listing:?}"
    );
    assert_read_back(&store, set);
    report
}

/// Every block of `set` reads back from `store` equal to its own encoding.
fn assert_read_back(store: &BlockStore, set: &BlockSet) {
    for block in &set.blocks {
        let read = store
            .read(block.id, block.uid)
            .unwrap_or_else(|e| panic!("{} reads back: {e}", block.id));
        assert!(
            encode(&read) == encode(block),
            "{} reads back as the set's block",
            block.id
        );
    }
}

#[test]
fn killing_a_live_run_leaves_every_block_file_valid() {
    let started = Instant::now();
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("blocks");
    let summary = tmp.path().join("s.json");
    let live = run_args("live", Some(&root), &summary);

    let simulated = tmp.path().join("simulated.json");
    let expected = run_to_completion(&run_args("simulate", None, &simulated), &simulated);
    let set = block_set();

    // Each run starts from what the last kill left: it must clean up and finish the store.
    type When = fn(&Listing) -> bool;
    let kills: [(&str, When, Duration); 3] = [
        ("first store entry", |l| l.blk + l.tmp > 0, Duration::ZERO),
        (
            "half the blocks stored",
            |l| l.blk >= BLOCKS / 2,
            Duration::ZERO,
        ),
        (
            "all blocks stored, +300 ms (mid-frame)",
            |l| l.blk == BLOCKS && l.tmp == 0,
            Duration::from_millis(300),
        ),
    ];
    let mut mid_run = 0;
    for (name, when, delay) in kills {
        let (landed, seen, waited) = kill_when(&live, &root, when, delay);
        let report = if landed == Landed::MidRun {
            mid_run += 1;
            assert!(!summary.exists(), "{name}: a killed run wrote its summary");
            Some(check_killed_store(&root, &set, &seen))
        } else {
            // The run finished before the signal: its summary is whole and its image right.
            assert_eq!(
                image_hash(&summary),
                expected,
                "{name}: finished run's image"
            );
            std::fs::remove_file(&summary).unwrap();
            None
        };
        eprintln!(
            "kill at {name}: {landed:?} after {:.3} s; at the kill {} .blk and {} .tmp; \
             in-process open of the remains: {report:?}",
            waited.as_secs_f64(),
            seen.blk,
            seen.tmp,
        );
    }
    eprintln!("{mid_run} of 3 kills landed mid-run");

    let hash = run_to_completion(&live, &summary);
    assert_eq!(
        hash, expected,
        "the live run after the kills renders the simulated image"
    );
    let (store, report) = BlockStore::open(&root, &set).expect("the store opens");
    assert_eq!(report.kept, BLOCKS, "{report:?}");
    assert_read_back(&store, &set);
    eprintln!("test took {:.2} s", started.elapsed().as_secs_f64());
}

#[test]
fn a_partly_written_file_is_not_trusted() {
    let started = Instant::now();
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("blocks");
    let summary = tmp.path().join("s.json");
    let live = run_args("live", Some(&root), &summary);
    let first = run_to_completion(&live, &summary);
    std::fs::remove_file(&summary).unwrap();

    let listing = list(&root);
    let [set_dir] = listing.set_dirs.as_slice() else {
        panic!("one set directory: {listing:?}");
    };
    assert_eq!((listing.blk, listing.tmp), (BLOCKS, 0), "{listing:?}");
    // A non-atomic writer killed halfway: the file cut short.
    let truncated = set_dir.join("b3.blk");
    let len = std::fs::metadata(&truncated).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&truncated)
        .unwrap()
        .set_len(len / 2)
        .unwrap();
    // Garbage after a whole file.
    let appended = set_dir.join("b7.blk");
    let mut bytes = std::fs::read(&appended).unwrap();
    bytes.extend_from_slice(b"garbage after the digest");
    std::fs::write(&appended, &bytes).unwrap();
    // Disk corruption: one byte flipped, the length unchanged.
    let flipped = set_dir.join("b11.blk");
    let mut bytes = std::fs::read(&flipped).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x40;
    std::fs::write(&flipped, &bytes).unwrap();

    let again = run_to_completion(&live, &summary);
    assert_eq!(again, first, "the rerun renders the same image");
    let set = block_set();
    let (store, report) = BlockStore::open(&root, &set).expect("the store opens");
    assert_eq!(
        report,
        StoreReport {
            kept: BLOCKS,
            ..StoreReport::default()
        },
        "the rerun replaced the bad files"
    );
    assert_read_back(&store, &set);
    eprintln!("test took {:.2} s", started.elapsed().as_secs_f64());
}
