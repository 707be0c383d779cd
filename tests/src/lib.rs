//! Cross-crate integration tests live in `integration/`; this library is empty on purpose.
