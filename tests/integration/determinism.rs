//! The same inputs give the same image hash, run after run and on 1 or 2 threads, in core and
//! blocked.

use harness::tracer::shading::RenderSettings;

use crate::common::{render, scene};

#[test]
fn same_hash_on_repeated_runs_and_thread_counts() {
    let settings = RenderSettings {
        width: 24,
        height: 16,
        spp: 2,
        max_depth: 5,
        seed: 5,
    };
    let scene = scene("kitchen", 0);
    for blocks in [None, Some(8)] {
        let hashes: Vec<String> = [1, 2, 2, 1]
            .iter()
            .map(|&threads| render(&scene, settings, blocks, threads).summary.image_hash)
            .collect();
        assert!(
            hashes.windows(2).all(|w| w[0] == w[1]),
            "{blocks:?}: {hashes:?}"
        );
    }
    let other_seed = render(
        &scene,
        RenderSettings {
            seed: 6,
            ..settings
        },
        None,
        2,
    )
    .summary
    .image_hash;
    assert_ne!(
        other_seed,
        render(&scene, settings, None, 2).summary.image_hash
    );
}
