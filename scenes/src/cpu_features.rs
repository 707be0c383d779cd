//! Hot code compiled for the CPU it runs on (the kernels' traversal, the top level's test of
//! every block): on x86-64, where the CPU has AVX2, BMI1, BMI2, LZCNT and POPCNT (detected at
//! run time), code compiled with them; elsewhere, and on CPUs without them, the portable build.
//! One binary runs everywhere.
//!
//! FMA is left out on purpose: glam 0.34 fuses the multiply and subtract of its `Vec3A::cross`
//! when compiled with FMA, which moves hit distances by an ulp and so changes images and
//! simulated work. The features here do not change a single result: without FMA, the same
//! floating-point operations run in the same order, only encoded differently (VEX), and the
//! integer work of traversal (bit scans, population counts, masks) gets its single instructions.

/// Calls `f`, compiled with this module's features where the CPU has them. Only code inlined
/// into `f`'s call gets them, so pass an `#[inline(always)]` closure that calls
/// `#[inline(always)]` code (obvhs's traversal and intersections are); code that is not inlined
/// runs as compiled, with the same results either way.
#[inline(always)]
pub fn on_this_cpu<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if has_features() {
        // SAFETY: the CPU has every feature `with_features` is compiled with.
        return unsafe { with_features(f) };
    }
    f()
}

/// Returns whether this CPU has every feature of [`with_features`] (std caches the detection).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn has_features() -> bool {
    is_x86_feature_detected!("avx2")
        && is_x86_feature_detected!("bmi1")
        && is_x86_feature_detected!("bmi2")
        && is_x86_feature_detected!("lzcnt")
        && is_x86_feature_detected!("popcnt")
}

/// Calls `f`, inlined into code compiled with AVX2 (and so AVX and SSE4.2), BMI1, BMI2, LZCNT
/// and POPCNT, and not FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
fn with_features<R>(f: impl FnOnce() -> R) -> R {
    f()
}
