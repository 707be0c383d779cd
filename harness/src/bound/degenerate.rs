//! The data bound's program on the runs it once failed: degenerate programs on which microlp's
//! simplex finds a singular basis. The bound must come from the fallback, close to the
//! exact optimum, and never fail the frame.

use schedulers::platform::{Overrides, Platform, SceneSize};

use super::{BlockWork, BoundInput};

/// Three unequal nodes on 10 GbE: a CPU node with a fast disk, a node of one GPU, and a node
/// of two GPUs that cannot overlap copies, each with a slow disk.
const PLATFORM: &str = r#"
description = "three unequal nodes, GPUs that cannot overlap copies"
[lan]
bandwidth_mb_s = 1180.0
latency_us = 100
[[node]]
name = "n0"
main_memory = { scene_fraction = 0.25, at_least_blocks = 2 }
disk = { bandwidth_mb_s = 2000, latency_ms = 0.1 }
[[node.cpu]]
name = "c0"
model = "i7-4790k"
[[node]]
name = "n1"
main_memory = { scene_fraction = 0.25, at_least_blocks = 2 }
disk = { bandwidth_mb_s = 150, latency_ms = 0.1 }
[[node.gpu]]
name = "g0"
model = "gtx-285"
memory = { scene_fraction = 0.1, at_least_blocks = 2 }
overlap_copies = true
[[node]]
name = "n2"
main_memory = { scene_fraction = 0.125, at_least_blocks = 2 }
disk = { bandwidth_mb_s = 150, latency_ms = 0.1 }
[[node.gpu]]
name = "g0"
model = "gtx-titan"
memory = { scene_fraction = 0.1, at_least_blocks = 2 }
overlap_copies = false
[[node.gpu]]
name = "g1"
model = "gtx-980"
memory = { scene_fraction = 0.1, at_least_blocks = 2 }
overlap_copies = false
"#;

/// The atrium (20,000 triangles, 16 blocks), 48x48, 2 spp, depth 4, seed 1, dmda, with
/// n2/g1 lost at 60% of the frame: each block's jobs, rays, nodes and triangles.
const WORK: [[u64; 4]; 16] = [
    [47, 3171, 14989, 6005],
    [11, 38, 124, 68],
    [9, 31, 100, 72],
    [12, 53, 302, 236],
    [30, 736, 1612, 658],
    [39, 1696, 4932, 2615],
    [36, 646, 1330, 689],
    [34, 1432, 3293, 1592],
    [46, 4783, 15637, 6473],
    [45, 7044, 20755, 8979],
    [38, 2661, 5939, 2855],
    [32, 4345, 11324, 5988],
    [7, 105, 436, 255],
    [34, 6795, 27497, 11014],
    [11, 144, 685, 456],
    [51, 12382, 75867, 21437],
];

/// Its blocks' bytes.
const BYTES: [u64; 16] = [
    80504, 80160, 79944, 80560, 80424, 79680, 79704, 80560, 80104, 79920, 79704, 80560, 80024,
    80000, 80024, 79920,
];

/// Returns what `f` makes of the failing run's bound input, every block on every disk.
fn failing<R>(f: impl FnOnce(&BoundInput) -> R) -> R {
    let size = SceneSize {
        total_bytes: BYTES.iter().sum(),
        largest_block: *BYTES.iter().max().unwrap(),
    };
    let instance = Platform::parse("three-unequal.toml", PLATFORM)
        .unwrap()
        .instantiate(None, size, &Overrides::default())
        .unwrap();
    let work: Vec<BlockWork> = WORK
        .iter()
        .map(|&[jobs, rays, nodes, triangles]| BlockWork {
            jobs,
            rays,
            nodes,
            triangles,
        })
        .collect();
    let disks: Vec<_> = instance.dcg.disks().collect();
    let homes = vec![disks; BYTES.len()];
    f(&BoundInput {
        instance: &instance,
        work: &work,
        block_bytes: &BYTES,
        homes: &homes,
    })
}

#[test]
fn the_simplex_alone_fails_on_the_degenerate_program() {
    let simplex = failing(|input| input.solve_with(good_lp::microlp, 1.0));
    assert!(simplex.is_err(), "{simplex:?}");
}

#[test]
fn the_bound_of_a_degenerate_program_comes_from_the_interior_point() {
    let bounds = failing(|input| input.bounds());
    let data = bounds.data_bound_s.clone().expect("the fallback solves it");
    // Above the compute and I/O bounds, below the frame the run took (0.0475 s).
    assert!(bounds.lower_bound_s < data && data < 0.0475, "{bounds:?}");
}

/// The interior point in units of the compute and I/O bound agrees with the simplex to 1e-7
/// where the simplex solves the program: the same run with every block's rays halved.
#[test]
fn the_interior_point_agrees_with_the_simplex_where_both_solve() {
    let (simplex, interior) = failing(|input| {
        let work: Vec<BlockWork> = input
            .work
            .iter()
            .map(|w| BlockWork {
                rays: w.rays / 2 + 1,
                ..*w
            })
            .collect();
        let input = BoundInput {
            work: &work,
            ..*input
        };
        let unit = input.compute_bound().max(input.io_bound());
        (
            input.solve_with(good_lp::microlp, 1.0),
            input.solve_with(good_lp::clarabel, unit),
        )
    });
    let (simplex, interior) = (simplex.unwrap(), interior.unwrap());
    assert!(
        (interior - simplex).abs() <= 1e-7 * simplex,
        "{interior} against {simplex}"
    );
}
