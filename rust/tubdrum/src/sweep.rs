//! Batched sweeps over variants × speeds with on-the-fly reductions.
