//! The strategies whole runs are drawn from: platforms of 1 to 6 nodes of mixed CPUs and GPUs
//! (GPU-only nodes, nodes without devices, a single disk or one per node among them), memories
//! from one block up, LAN and disk figures across their ranges, every placement; a small
//! frame; any registered policy with accepted parameter values; and a fault schedule made of
//! the platform's own names.

use proptest::prelude::*;
use schedulers::params::Accepts;
use schedulers::registry::POLICIES;

use harness::tracer::shading::RenderSettings;

use super::case::{Case, Gpu, Memory, Node};

const CPUS: [&str; 5] = [
    "xeon-x5670",
    "i7-4770k",
    "i7-4790k",
    "xeon-e5-2690",
    "xeon-e5-2690-v3",
];
const GPUS: [&str; 7] = [
    "gtx-285",
    "tesla-c2075",
    "gtx-480",
    "gtx-580",
    "gtx-titan",
    "gtx-titan-x",
    "gtx-980",
];

/// A memory of one block up: a few blocks, or a share of the scene (at least one block).
fn memory() -> impl Strategy<Value = Memory> {
    prop_oneof![
        3 => prop::sample::select(vec![1.0, 1.5, 2.0, 3.0, 8.0]).prop_map(Memory::Blocks),
        1 => prop::sample::select(vec![0.01, 0.1, 0.5, 2.0]).prop_map(Memory::Share),
    ]
}

fn gpu() -> impl Strategy<Value = Gpu> {
    (
        prop::sample::select(&GPUS[..]),
        any::<bool>(),
        prop::sample::select(vec![1.0, 1.5, 2.0, 4.0]),
    )
        .prop_map(|(model, overlap, memory_blocks)| Gpu {
            model,
            overlap,
            memory_blocks,
        })
}

/// A disk: MB/s from an old hard disk's to beyond an NVMe drive's, latency up to 10 ms.
fn disk() -> impl Strategy<Value = (f64, f64)> {
    (
        prop::sample::select(vec![20.0, 100.0, 500.0, 3000.0, 20000.0]),
        prop::sample::select(vec![0.0, 0.05, 1.0, 10.0]),
    )
}

fn node() -> impl Strategy<Value = Node> {
    (
        prop::collection::vec(prop::sample::select(&CPUS[..]), 0..=2),
        prop::collection::vec(gpu(), 0..=2),
        memory(),
        prop::option::weighted(0.6, disk()),
    )
        .prop_map(|(cpus, gpus, main, disk)| Node {
            cpus,
            gpus,
            main,
            disk,
        })
}

/// Nodes of a platform: 1 to 6; sometimes only the first has a disk (a single disk).
fn nodes() -> impl Strategy<Value = Vec<Node>> {
    (prop::collection::vec(node(), 1..=6), any::<bool>(), disk()).prop_map(
        |(mut nodes, single, first)| {
            if single {
                for n in &mut nodes[1..] {
                    n.disk = None;
                }
                nodes[0].disk = Some(first);
            }
            nodes
        },
    )
}

/// A policy's text: its name and some of its parameters at values they accept.
fn scheduler() -> BoxedStrategy<String> {
    (0..POLICIES.len())
        .prop_flat_map(|i| {
            let entry = &POLICIES[i];
            let values: Vec<BoxedStrategy<Option<String>>> = entry
                .params
                .iter()
                .map(|param| {
                    let name = param.name;
                    prop::option::of(accepted(param.accepts))
                        .prop_map(move |v| v.map(|v| format!("{name}={v}")))
                        .boxed()
                })
                .collect();
            values.prop_map(move |pairs| {
                let pairs: Vec<String> = pairs.into_iter().flatten().collect();
                if pairs.is_empty() {
                    entry.name.to_owned()
                } else {
                    format!("{}({})", entry.name, pairs.join(", "))
                }
            })
        })
        .boxed()
}

/// A value a parameter accepts.
fn accepted(accepts: Accepts) -> BoxedStrategy<String> {
    match accepts {
        Accepts::Number { min, max } | Accepts::Millis { min, max } => {
            (min..=max).prop_map(|x| format!("{x:?}")).boxed()
        }
        Accepts::Count { min, max } => (min..=max.min(8)).prop_map(|x| x.to_string()).boxed(),
        Accepts::Switch => prop::sample::select(&["on", "off"][..])
            .prop_map(str::to_owned)
            .boxed(),
        Accepts::Choice(words) => prop::sample::select(words).prop_map(str::to_owned).boxed(),
    }
}

/// A frame small enough for milliseconds.
fn settings() -> impl Strategy<Value = RenderSettings> {
    (2..=8u32, 2..=8u32, 1..=2u32, 1..=5u32, 0..4u64).prop_map(
        |(width, height, spp, max_depth, seed)| RenderSettings {
            width,
            height,
            spp,
            max_depth,
            seed,
        },
    )
}

/// A time: a share of the fault-free frame, or a few simulated milliseconds.
fn time() -> impl Strategy<Value = String> {
    prop_oneof![
        (0..=100u32).prop_map(|p| format!("{p}%")),
        prop::sample::select(vec!["0s", "0.1ms", "2ms"]).prop_map(str::to_owned),
    ]
}

/// A fault on the platform of `nodes`, by its own names: a device, a node (the client's too,
/// which is refused) or a channel slowed.
fn fault(nodes: &[Node]) -> BoxedStrategy<String> {
    let devices: Vec<String> = nodes
        .iter()
        .enumerate()
        .flat_map(|(i, n)| n.devices(&format!("n{i}")))
        .chain(["fastest-gpu".to_owned()])
        .collect();
    // The client's node (n0) only where it is the only one: losing it is refused.
    let names: Vec<String> = (usize::from(nodes.len() > 1)..nodes.len())
        .map(|i| format!("n{i}"))
        .collect();
    let mut channels: Vec<String> = Vec::new();
    for (i, n) in nodes.iter().enumerate() {
        if n.disk.is_some() {
            channels.push(format!("n{i}/disk->n{i}/main"));
        }
        for j in 0..n.gpus.len() {
            channels.push(format!("n{i}/main->n{i}/g{j}"));
        }
        if nodes.len() > 1 {
            channels.push(format!("n{i}/main->n{}/main", (i + 1) % nodes.len()));
        }
    }
    if channels.is_empty() {
        // No channel to slow: a name the platform lacks, refused.
        channels.push("n0/disk->n0/main".into());
    }
    let slow = (
        prop::sample::select(channels),
        prop::sample::select(vec![1.5, 4.0, 100.0]),
        (0..=90u32, 1..=60u32),
    )
        .prop_map(|(c, f, (a, d))| format!("slow {c} x{f:?} @ {a}%..{}%", (a + d).min(100)));
    prop_oneof![
        (prop::sample::select(devices), time()).prop_map(|(d, t)| format!("device {d} @ {t}")),
        (prop::sample::select(names), time()).prop_map(|(n, t)| format!("node {n} @ {t}")),
        slow,
    ]
    .boxed()
}

/// A whole run.
pub fn case() -> impl Strategy<Value = Case> {
    (
        nodes(),
        (
            prop::sample::select(vec![10.0, 118.0, 1180.0, 12500.0]),
            0.0..200.0f64,
        ),
    )
        .prop_flat_map(|(nodes, lan)| {
            let faults = prop::option::weighted(
                0.4,
                prop::collection::vec(fault(&nodes), 1..=2).prop_map(|f| f.join("; ")),
            );
            let run = (
                prop::sample::select(&["cornell", "atrium"][..]),
                1..=8usize,
                settings(),
                scheduler(),
                prop::sample::select(vec![0.0, 0.0, 0.3]),
                any::<(bool, bool)>(),
                prop::sample::select(vec![1.0, 1.0, 10.0, 1000.0]),
                prop::sample::select(vec![1.0, 1.0, 20.0]),
                prop::sample::select(vec![None, Some("every-disk"), Some("spread")]),
            );
            (Just(nodes), Just(lan), run, faults)
        })
        .prop_map(|(nodes, lan, run, faults)| {
            let (
                scene,
                blocks,
                settings,
                scheduler,
                noise,
                flags,
                block_scale,
                setup_scale,
                placement,
            ) = run;
            Case {
                nodes,
                lan,
                scene,
                blocks,
                settings,
                scheduler,
                noise,
                pages: flags.0,
                progressive: flags.1,
                block_scale,
                setup_scale,
                placement,
                faults,
            }
        })
}
