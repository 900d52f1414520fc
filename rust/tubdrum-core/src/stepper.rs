//! Fixed-step structural-dynamics time stepping (no heap, caller's buffers).
