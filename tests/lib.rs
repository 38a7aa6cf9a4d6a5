//! Cross-crate pipeline tests of stancekit live in `scenarios.rs` (one test binary).
