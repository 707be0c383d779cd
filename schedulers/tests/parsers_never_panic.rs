//! Property tests: the platform and catalog TOML parsers, a parsed platform's instantiation,
//! and a scheduler's `name(key=value, ...)` text give a value or a named error on any input,
//! never a panic. Inputs are arbitrary text, and valid documents (the shipped platforms and
//! catalog, and generated platforms) with bad values, missing, repeated and cut lines.
//!
//! `PROPTEST_CASES=N` sets the cases of each property (500 by default).

#[path = "support/mutate.rs"]
mod mutate;

use mutate::{bad_value, config};
use proptest::prelude::*;
use schedulers::dcg::Placement;
use schedulers::params::Param;
use schedulers::platform::catalog::Catalog;
use schedulers::platform::disks::DiskFigures;
use schedulers::platform::{Capacity, Overrides, Platform, PlatformError, SHIPPED, SceneSize};
use schedulers::registry::{self, POLICIES};

const CASES: u32 = 500;

const CATALOG: &str = include_str!("../platforms/catalog.toml");

/// Every key and table header of platform and catalog files.
const PLATFORM_KEYS: &[&str] = &[
    "description",
    "name",
    "count",
    "main_memory",
    "disk",
    "model",
    "memory",
    "overlap_copies",
    "devices",
    "nodes",
    "lan",
    "bandwidth_mb_s",
    "latency_us",
    "latency_ms",
    "gb",
    "scene_fraction",
    "blocks",
    "at_least_blocks",
    "kind",
    "spec",
    "gflops",
    "efficiency",
    "setup_us",
    "memory_gb",
    "pcie_gb_s",
    "main_memory.gb",
    "disk.bandwidth_mb_s",
    "[[node]]",
    "[[node.cpu]]",
    "[[node.gpu]]",
    "[[composition]]",
    "[lan]",
    "[models.own]",
    "[models.xeon-x5670]",
    "[xeon-x5670]",
    "[own]",
];

/// Values of platform fields: models, devices, nodes and compositions known and not.
const PLATFORM_VALUES: &[&str] = &[
    "\"gtx-580\"",
    "\"xeon-x5670\"",
    "\"z80\"",
    "\"cpu\"",
    "\"gpu\"",
    "\"tpu\"",
    "[\"cpu0\"]",
    "[\"cpu0\", \"cpu0\"]",
    "[\"gtx580\", \"nope\"]",
    "[\"ws/cpu0\"]",
    "[\"node0\", \"node9\"]",
    "[]",
    "{ gb = 2.0 }",
    "{ scene_fraction = 0.5, at_least_blocks = 1e300 }",
    "{ blocks = 0.5 }",
    "{ bandwidth_mb_s = 1.0, latency_us = 1.0, latency_ms = 1.0 }",
    "{ bandwidth_mb_s = 1e-300 }",
    "300",
];

/// Models of each kind (the catalog's, and a platform's own `own`), and names that are none.
const CPU_MODELS: &[&str] = &["xeon-x5670", "i7-4770k", "local-core", "own-cpu"];
const GPU_MODELS: &[&str] = &["gtx-285", "tesla-c2075", "gtx-580", "lavapipe", "own-gpu"];
const OTHER_MODELS: &[&str] = &["z80", "", "own", "Xeon-X5670", "gtx-580 "];

/// Checks a platform error: it has a message and names its source.
fn named(error: &PlatformError, source: &str) {
    let shown = error.to_string();
    assert!(!error.message.is_empty(), "empty message: {error:?}");
    assert!(
        shown.starts_with(source),
        "`{shown}` does not name `{source}`"
    );
}

/// A number for a field: mostly sensible, now and then any bad value.
fn number() -> BoxedStrategy<String> {
    prop_oneof![
        150 => prop::sample::select(&["1.0", "0.5", "2", "16.0", "0.0625", "500.0"][..])
            .prop_map(str::to_owned),
        1 => bad_value(),
    ]
    .boxed()
}

/// An inline capacity table: mostly one of its sizes (maybe with a floor), else any of its
/// fields; each value maybe bad.
fn capacity() -> BoxedStrategy<String> {
    const SIZES: &[&str] = &["gb", "scene_fraction", "blocks"];
    let field = |name: &'static str| {
        prop::option::weighted(0.4, number()).prop_map(move |v| v.map(|v| format!("{name} = {v}")))
    };
    let one = (
        prop::sample::select(SIZES),
        number(),
        field("at_least_blocks"),
    )
        .prop_map(|(size, v, floor)| vec![Some(format!("{size} = {v}")), floor]);
    let any_fields = (
        field("gb"),
        field("scene_fraction"),
        field("blocks"),
        field("at_least_blocks"),
    )
        .prop_map(|(a, b, c, d)| vec![a, b, c, d]);
    prop_oneof![40 => one, 1 => any_fields]
        .prop_map(|fields| {
            let fields: Vec<String> = fields.into_iter().flatten().collect();
            format!("{{ {} }}", fields.join(", "))
        })
        .boxed()
}

/// A disk or LAN link.
fn link() -> BoxedStrategy<String> {
    let latencies = prop_oneof![
        30 => Just((None, None)),
        3 => number().prop_map(|v| (Some(v), None)),
        3 => number().prop_map(|v| (None, Some(v))),
        1 => (number(), number()).prop_map(|(a, b)| (Some(a), Some(b))),
    ];
    (number(), latencies)
        .prop_map(|(bandwidth, (us, ms))| {
            let mut fields = vec![format!("bandwidth_mb_s = {bandwidth}")];
            fields.extend(us.map(|v| format!("latency_us = {v}")));
            fields.extend(ms.map(|v| format!("latency_ms = {v}")));
            format!("{{ {} }}", fields.join(", "))
        })
        .boxed()
}

/// A device of a node, `[[node.cpu]]` or `[[node.gpu]]`, as (name, text after the name): the
/// model mostly of its kind, else unknown or of the other kind.
fn device(list: &'static str) -> BoxedStrategy<(String, String)> {
    let (models, others) = if list == "cpu" {
        (CPU_MODELS, GPU_MODELS)
    } else {
        (GPU_MODELS, CPU_MODELS)
    };
    let model = prop_oneof![
        80 => prop::sample::select(models),
        1 => prop::sample::select(OTHER_MODELS),
        1 => prop::sample::select(others),
    ];
    (
        prop::sample::select(&["c", "c0", "g", "gpu", "n/c", ""][..]),
        model,
        prop::option::of(capacity()),
        prop::option::of(any::<bool>()),
    )
        .prop_map(move |(name, model, memory, overlap)| {
            let mut text = format!("model = \"{model}\"\n");
            if let Some(m) = memory {
                text += &format!("memory = {m}\n");
            }
            if let Some(o) = overlap {
                text += &format!("overlap_copies = {o}\n");
            }
            (name.to_owned(), text)
        })
        .boxed()
}

/// A node with its devices, as (name, text after the name). Devices are mostly named `c0`,
/// `c1`, ..., `g0`, ...; else by names that may repeat.
fn node() -> BoxedStrategy<(String, String)> {
    let count = prop_oneof![
        60 => prop::sample::select(&["1", "2", "3"][..]).prop_map(str::to_owned),
        3 => prop::sample::select(&["0", "-1", "1.5", "\"2\"", "4294967295", "257"][..])
            .prop_map(str::to_owned),
        1 => bad_value(),
    ];
    (
        prop::sample::select(&["n", "m", "n0", "", "n/x"][..]),
        prop::option::weighted(0.3, count),
        prop::option::weighted(0.995, capacity()),
        prop::option::weighted(0.8, link()),
        prop::collection::vec(device("cpu"), 0..3),
        prop::collection::vec(device("gpu"), 0..3),
        prop::bool::weighted(0.95),
    )
        .prop_map(|(name, count, main, disk, cpus, gpus, tidy)| {
            let mut text = String::new();
            if let Some(c) = count {
                text += &format!("count = {c}\n");
            }
            if let Some(m) = main {
                text += &format!("main_memory = {m}\n");
            }
            if let Some(d) = disk {
                text += &format!("disk = {d}\n");
            }
            for (list, devices) in [("cpu", cpus), ("gpu", gpus)] {
                for (j, (device, rest)) in devices.into_iter().enumerate() {
                    let device = if tidy {
                        format!("{}{j}", &list[..1])
                    } else {
                        device
                    };
                    text += &format!("[[node.{list}]]\nname = \"{device}\"\n{rest}");
                }
            }
            (name.to_owned(), text)
        })
        .boxed()
}

/// A device model of the platform's own, `[models.NAME]` (`own-gpu` a GPU, any other a CPU),
/// each field maybe missing or bad.
fn own_model(name: &'static str) -> BoxedStrategy<String> {
    let field = |name: &'static str, value: BoxedStrategy<String>| {
        prop::option::weighted(0.995, value).prop_map(move |v| v.map(|v| format!("{name} = {v}\n")))
    };
    let kind = prop_oneof![
        100 => Just(None),
        1 => Just(Some("\"gpu\"".to_owned())),
        1 => bad_value().prop_map(Some),
    ];
    let efficiency = prop_oneof![100 => Just("0.3".to_owned()), 1 => number()].boxed();
    (
        kind,
        field("spec", Just("\"s\"".to_owned()).boxed()),
        field("gflops", number().boxed()),
        field("efficiency", efficiency),
        field("setup_us", number().boxed()),
        field("memory_gb", number().boxed()),
        field("pcie_gb_s", number().boxed()),
    )
        .prop_map(move |(kind, b, c, d, e, f, g)| {
            let own = if name == "own-gpu" {
                "\"gpu\""
            } else {
                "\"cpu\""
            };
            let kind = format!("kind = {}\n", kind.as_deref().unwrap_or(own));
            let fields: String = [Some(kind), b, c, d, e, f, g]
                .into_iter()
                .flatten()
                .collect();
            format!("[models.{name}]\n{fields}")
        })
        .boxed()
}

/// A composition naming devices (plain, `node/device`, unknown, ambiguous) and nodes.
fn composition() -> BoxedStrategy<String> {
    let devices = prop_oneof![
        30 => prop::sample::select(&["c0", "c1", "g0", "g1", "n/c0", "n0/g0", "m/c0"][..]),
        1 => prop::sample::select(&["x", "", "c", "n", "n0/", "/c0"][..]),
    ];
    let nodes = prop_oneof![
        30 => prop::sample::select(&["n", "m", "n0", "n1"][..]),
        1 => prop::sample::select(&["x", "", "n/c0", "N"][..]),
    ];
    (
        prop::sample::select(&["all", "one", "", "two", "three"][..]),
        prop::option::weighted(0.9, prop::collection::vec(devices, 0..4)),
        prop::option::weighted(0.3, prop::collection::vec(nodes, 0..3)),
    )
        .prop_map(|(name, devices, nodes)| {
            let list = |v: Vec<&str>| {
                let quoted: Vec<String> = v.iter().map(|s| format!("{s:?}")).collect();
                format!("[{}]", quoted.join(", "))
            };
            let mut text = format!("[[composition]]\nname = \"{name}\"\n");
            if let Some(d) = devices {
                text += &format!("devices = {}\n", list(d));
            }
            if let Some(n) = nodes {
                text += &format!("nodes = {}\n", list(n));
            }
            text
        })
        .boxed()
}

/// A generated platform file: nodes (mostly named `n`, `m`, ...; else by names that may
/// repeat), their devices, own models, a LAN and compositions, each part now and then
/// missing or bad.
fn generated_platform() -> BoxedStrategy<String> {
    (
        prop::option::weighted(0.995, Just("description = \"p\"\n")),
        prop::option::weighted(0.8, link()),
        prop::collection::vec(node(), 1..4),
        (
            prop::option::weighted(0.9, own_model("own-cpu")),
            prop::option::weighted(0.9, own_model("own-gpu")),
            prop::option::weighted(0.02, own_model("xeon-x5670")),
        ),
        prop::collection::vec(composition(), 0..3),
        prop::bool::weighted(0.9),
    )
        .prop_map(|(description, lan, nodes, models, compositions, tidy)| {
            let mut text = description.unwrap_or_default().to_owned();
            if let Some(l) = lan {
                text += &format!("lan = {l}\n");
            }
            for (k, (name, rest)) in nodes.into_iter().enumerate() {
                let name = if tidy {
                    ["n", "m", "o"][k].to_owned()
                } else {
                    name
                };
                text += &format!("[[node]]\nname = \"{name}\"\n{rest}");
            }
            let models: String = [models.0, models.1, models.2]
                .into_iter()
                .flatten()
                .collect();
            text + &models + &compositions.concat()
        })
        .boxed()
}

/// A shipped platform with a few lines mutated, or a generated one, mutated or not.
fn near_valid_platform() -> BoxedStrategy<String> {
    let shipped: Vec<String> = SHIPPED.iter().map(|(_, t)| t.to_string()).collect();
    prop_oneof![
        2 => mutate::mutated(shipped, PLATFORM_KEYS, PLATFORM_VALUES, 4),
        2 => generated_platform(),
        1 => (generated_platform(), mutate::mutations(PLATFORM_KEYS, PLATFORM_VALUES, 2))
            .prop_map(|(t, m)| mutate::apply(&t, &m)),
    ]
    .boxed()
}

/// Any f64, weighted towards the edges a capacity or a bandwidth meets.
fn any_real() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        prop::sample::select(
            &[
                0.0,
                -0.0,
                -1.0,
                1e-9,
                0.5,
                1.0,
                2.0,
                1e300,
                f64::MAX,
                f64::MIN_POSITIVE,
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY
            ][..]
        ),
    ]
}

/// A capacity as an override gives it.
fn capacity_override() -> BoxedStrategy<Capacity> {
    (
        prop::option::of(any_real()),
        prop::option::of(any_real()),
        prop::option::of(any_real()),
        prop::option::of(any_real()),
    )
        .prop_map(|(gb, scene_fraction, blocks, at_least_blocks)| Capacity {
            gb,
            scene_fraction,
            blocks,
            at_least_blocks,
        })
        .boxed()
}

/// Overrides of every kind, each maybe out of range.
fn overrides() -> BoxedStrategy<Overrides> {
    (
        prop::option::of(capacity_override()),
        prop::option::of(capacity_override()),
        prop::option::of(any_real()),
        prop::option::of((any_real(), any_real())),
        prop::option::of(prop::sample::select(
            &[Placement::EveryDisk, Placement::Spread][..],
        )),
        prop::option::of(any::<u64>()),
    )
        .prop_map(|(gpu, main, lan, disk, placement, scene_bytes)| Overrides {
            gpu_memory: gpu,
            main_memory: main,
            lan_bandwidth_mb_s: lan,
            disk: disk.map(|(bandwidth_mb_s, latency_s)| DiskFigures {
                bandwidth_mb_s,
                latency_s,
            }),
            placement,
            memory_scene_bytes: scene_bytes,
        })
        .boxed()
}

/// A scene's size: ordinary, zero, huge, or a largest block beyond the total.
fn scene_size() -> BoxedStrategy<SceneSize> {
    let bytes = prop_oneof![
        3 => Just(1_000_000u64),
        3 => Just(64_000_000u64),
        1 => Just(0u64),
        1 => Just(1u64),
        1 => Just(u64::MAX),
        1 => any::<u64>(),
    ];
    (bytes.clone(), bytes)
        .prop_map(|(total_bytes, largest_block)| SceneSize {
            total_bytes,
            largest_block,
        })
        .boxed()
}

/// Instantiates every composition of a parsed platform (and none, and an unknown one); an
/// instance's blocks must have a home to be read from.
fn instantiate_all(platform: &Platform, size: SceneSize, overrides: &Overrides) {
    let mut compositions: Vec<Option<String>> =
        platform.compositions().into_iter().map(Some).collect();
    compositions.extend([None, Some("no-such-composition".into())]);
    for composition in compositions {
        match platform.instantiate(composition.as_deref(), size, overrides) {
            Ok(instance) => {
                let dcg = &instance.dcg;
                assert!(!dcg.devices.is_empty(), "an instance without devices");
                assert_eq!(instance.costs.len(), dcg.devices.len());
                for block in [0, 1, 7] {
                    assert!(
                        !dcg.homes(block).is_empty(),
                        "block {block} has no home disk"
                    );
                }
            }
            Err(e) => named(&e, &platform.name),
        }
    }
}

proptest! {
    #![proptest_config(config(CASES))]

    #[test]
    fn platform_parse_of_any_text_returns(text in any::<String>()) {
        if let Err(e) = Platform::parse("p.toml", &text) {
            named(&e, "p.toml");
        }
    }

    #[test]
    fn platform_parse_of_near_valid_text_returns(text in near_valid_platform()) {
        if let Err(e) = Platform::parse("p.toml", &text) {
            named(&e, "p.toml");
        }
    }

    #[test]
    fn a_parsed_platform_instantiates_or_names_the_fault(
        text in near_valid_platform(),
        size in scene_size(),
        overrides in overrides(),
    ) {
        if let Ok(platform) = Platform::parse("p.toml", &text) {
            instantiate_all(&platform, size, &Overrides::default());
            instantiate_all(&platform, size, &overrides);
        }
    }

    #[test]
    fn catalog_parse_of_any_text_returns(text in any::<String>()) {
        if let Err(e) = Catalog::parse(&text) {
            named(&e, "catalog.toml");
        }
    }

    #[test]
    fn catalog_parse_of_near_valid_text_returns(
        text in mutate::mutated(vec![CATALOG.to_owned()], PLATFORM_KEYS, PLATFORM_VALUES, 4),
    ) {
        if let Err(e) = Catalog::parse(&text) {
            named(&e, "catalog.toml");
        }
    }

    #[test]
    fn scheduler_text_of_any_text_returns(text in any::<String>()) {
        if let Err(e) = registry::build(&text) {
            prop_assert!(!e.is_empty());
        }
    }

    #[test]
    fn scheduler_text_of_every_policy_returns(text in scheduler_text()) {
        if let Err(e) = registry::build(&text) {
            prop_assert!(!e.is_empty());
            prop_assert!(e.starts_with("scheduler") || e.starts_with("unknown scheduler"), "{e}");
        }
    }

    #[test]
    fn a_setting_of_accepted_values_builds(text in accepted_setting()) {
        prop_assert!(registry::build(&text).is_ok(), "{text}: {:?}", registry::build(&text).err());
    }
}

/// A value of the kind a parameter accepts, or near it: out of range, of another kind, odd
/// text.
fn param_value(accepts: schedulers::params::Accepts) -> BoxedStrategy<String> {
    use schedulers::params::Accepts;
    let odd = prop_oneof![
        prop::sample::select(
            &[
                "",
                "nan",
                "NaN",
                "inf",
                "-inf",
                "-0",
                "-1",
                "1e400",
                "on",
                "off",
                "yes",
                "1",
                "0",
                "0.5",
                "=",
                "(",
                ")",
                ",",
                "static",
                "timeline",
                "start",
                "literal",
                "18446744073709551616",
                "+1",
                " 1 ",
                "1_000",
            ][..]
        )
        .prop_map(str::to_owned),
        any::<f64>().prop_map(|x| x.to_string()),
        any::<u64>().prop_map(|x| x.to_string()),
        "[^,()]{0,6}",
    ];
    match accepts {
        Accepts::Number { min, max } | Accepts::Millis { min, max } => {
            prop_oneof![(min..=max).prop_map(|x| x.to_string()), odd].boxed()
        }
        Accepts::Count { min, max } => {
            prop_oneof![(min..=max).prop_map(|x| x.to_string()), odd].boxed()
        }
        Accepts::Switch => prop_oneof![
            prop::sample::select(&["on", "off"][..]).prop_map(str::to_owned),
            odd
        ]
        .boxed(),
        Accepts::Choice(words) => {
            prop_oneof![prop::sample::select(words).prop_map(str::to_owned), odd].boxed()
        }
    }
}

/// Every parameter of every policy, with the policy it belongs to.
fn all_params() -> Vec<(usize, Param)> {
    POLICIES
        .iter()
        .enumerate()
        .flat_map(|(i, p)| p.params.iter().map(move |param| (i, *param)))
        .collect()
}

/// A policy's text, near valid: its name (maybe cut, spaced or in capitals), then maybe
/// parameters, mostly its own, with values accepted or not, separated and closed or not.
fn scheduler_text() -> BoxedStrategy<String> {
    let all = all_params();
    (0..POLICIES.len(), any::<u8>())
        .prop_flat_map(move |(i, style)| {
            let own: Vec<Param> = POLICIES[i].params.to_vec();
            let others: Vec<Param> = all.iter().map(|(_, p)| *p).collect();
            let param = if own.is_empty() || style % 4 == 0 {
                prop::sample::select(others)
            } else {
                prop::sample::select(own)
            };
            let pair = (param, any::<u8>()).prop_flat_map(|(param, spacing)| {
                let key = match spacing % 8 {
                    0 => prop_oneof![Just(String::new()), "[a-z_]{1,8}"].boxed(),
                    1 => Just(format!(" {} ", param.name.to_uppercase())).boxed(),
                    _ => Just(param.name.to_owned()).boxed(),
                };
                (key, param_value(param.accepts)).prop_map(move |(k, v)| match spacing % 16 {
                    0 => k,
                    1 => format!("{k}=={v}"),
                    2 => format!(" {k} = {v} "),
                    _ => format!("{k}={v}"),
                })
            });
            let name = POLICIES[i].name;
            let name = match style % 16 {
                0 => name.to_uppercase(),
                1 => format!(" {name} "),
                2 => name[..name.len() / 2].to_owned(),
                3 => format!("{name}x"),
                _ => name.to_owned(),
            };
            (
                prop::collection::vec(pair, 0..5),
                prop::sample::select(&["(", "(", "(", "(", "( ", "((", "", "[", ")"][..]),
                prop::sample::select(&[",", ",", ", ", ",,", ";", " "][..]),
                prop::sample::select(&[")", ")", ")", " )", "", "))", "),", ")x", "(", ",)"][..]),
            )
                .prop_map(move |(pairs, open, sep, close)| {
                    if pairs.is_empty() && style % 2 == 0 {
                        name.clone()
                    } else {
                        format!("{name}{open}{}{close}", pairs.join(sep))
                    }
                })
        })
        .boxed()
}

/// A policy's text of accepted values for some of its own parameters, each at most once.
fn accepted_setting() -> BoxedStrategy<String> {
    (0..POLICIES.len())
        .prop_flat_map(|i| {
            let entry = &POLICIES[i];
            let values: Vec<BoxedStrategy<Option<String>>> = entry
                .params
                .iter()
                .map(|param| {
                    let name = param.name;
                    prop::option::of(accepted_value(param.accepts))
                        .prop_map(move |v| v.map(|v| format!("{name}={v}")))
                        .boxed()
                })
                .collect();
            values.prop_map(move |pairs| {
                let pairs: Vec<String> = pairs.into_iter().flatten().collect();
                format!("{}({})", entry.name, pairs.join(", "))
            })
        })
        .boxed()
}

/// A value a parameter accepts.
fn accepted_value(accepts: schedulers::params::Accepts) -> BoxedStrategy<String> {
    use schedulers::params::Accepts;
    match accepts {
        Accepts::Number { min, max } | Accepts::Millis { min, max } => {
            (min..=max).prop_map(|x| x.to_string()).boxed()
        }
        Accepts::Count { min, max } => (min..=max).prop_map(|x| x.to_string()).boxed(),
        Accepts::Switch => prop::sample::select(&["on", "off"][..])
            .prop_map(str::to_owned)
            .boxed(),
        Accepts::Choice(words) => prop::sample::select(words).prop_map(str::to_owned).boxed(),
    }
}

/// The scheduler texts proptest found or that sit at the edges, as plain tests.
#[test]
fn scheduler_texts_at_the_edges_are_named() {
    for text in [
        "",
        "(",
        ")",
        "()",
        "(=)",
        "gmb(",
        "gmb)",
        "gmb((",
        "gmb(=)",
        "gmb(,)",
        "gmb(horizon_ms)",
        "gmb(horizon_ms=nan)",
        "gmb(horizon_ms=inf)",
        "gmb(horizon_ms=1e400)",
        "budge2009(depth=18446744073709551616)",
        "budge2009(depth=-1)",
        "é(",
        "gmb(é=é)",
    ] {
        if let Err(e) = registry::build(text) {
            assert!(!e.is_empty(), "{text}");
        }
    }
}
