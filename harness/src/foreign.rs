//! `Deserialize` for the types of other crates that a run's summary holds (their crates derive
//! `Serialize` only), so that a sweep shard's records read back whole
//! ([`crate::sweep::part`]). Serde's remote derive checks each mirror against its type: a
//! field added there and missing here does not compile.

use serde::{Deserialize, Deserializer};

/// [`engine::PrefetchCounts`], field for field.
#[derive(Deserialize)]
#[serde(remote = "engine::PrefetchCounts")]
pub(crate) struct PrefetchCounts {
    issued: u64,
    arrived: u64,
    used: u64,
    evicted_unused: u64,
    unused_at_end: u64,
    never_started: u64,
    dropped: u64,
}

/// [`scenes::blocks::StoreReport`], field for field.
#[derive(Deserialize)]
#[serde(remote = "scenes::blocks::StoreReport")]
struct StoreReport {
    kept: usize,
    written: usize,
    replaced: usize,
    stale_temporaries: usize,
}

/// Reads an optional [`scenes::blocks::StoreReport`].
pub(crate) fn store_report<'de, D: Deserializer<'de>>(
    deserializer: D,
) -> Result<Option<scenes::blocks::StoreReport>, D::Error> {
    #[derive(Deserialize)]
    struct Report(#[serde(with = "StoreReport")] scenes::blocks::StoreReport);
    Ok(Option::<Report>::deserialize(deserializer)?.map(|Report(r)| r))
}
