//! Criterion benchmarks of stancekit: `cargo bench -p benches`. Inputs come from `assets/`.
