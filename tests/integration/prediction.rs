//! gmb-predict reports its prediction misses, and prefetches are counted: the rates are
//! shares, the total is their sum (as Table 2 sums them), and wasted prefetch bytes are part
//! of the bytes moved.

use harness::run::{RunRequest, run_with_blocks};
use harness::tracer::shading::RenderSettings;
use scenes::{BlockSet, Subdivision};

use crate::common::scene;

#[test]
fn gmb_predict_reports_its_misses_and_its_prefetches() {
    let atrium = scene("atrium", 10_000);
    let blocks = BlockSet::build(&atrium, 16, Subdivision::KdTree).unwrap();
    let settings = RenderSettings {
        width: 32,
        height: 32,
        spp: 2,
        max_depth: 4,
        seed: 5,
    };
    let request = RunRequest {
        composition: Some("4node".into()),
        threads: Some(2),
        ..RunRequest::new(settings, 16, "cluster4a", "gmb-predict")
    };
    let run = harness::pool::in_pool(Some(2), || run_with_blocks(&atrium, &blocks, &request, 0.0))
        .unwrap()
        .unwrap();
    let s = &run.summary;
    let figure = |name: &str| *s.figures.get(name).unwrap_or_else(|| panic!("{name}"));
    assert!(figure("predicted_jobs") > 0.0);
    let (ordering, fetching) = (figure("mis_ordering_rate"), figure("mis_fetching_rate"));
    assert!((0.0..=1.0).contains(&ordering) && (0.0..=1.0).contains(&fetching));
    assert_eq!(figure("prediction_miss_rate"), ordering + fetching);
    assert!(s.wasted_prefetch_bytes <= s.bytes_moved);
    let json = serde_json::to_value(s).unwrap();
    for key in [
        "predicted_jobs",
        "mis_ordering_rate",
        "mis_fetching_rate",
        "prediction_miss_rate",
    ] {
        assert!(
            json["figures"].get(key).is_some(),
            "summary lacks figures.{key}"
        );
    }
    assert!(json.get("wasted_prefetch_bytes").is_some());
}
