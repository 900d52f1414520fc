//! Runtime choice of the instruction set for the hot loops.
//!
//! The wheel is built for the x86-64 baseline (SSE2), so that it runs on every CPU; `pulp` detects
//! AVX2 + FMA once and runs a kernel through a copy of it compiled for them. Rust never contracts
//! a·b + c into a fused multiply-add by itself, so both copies do the same IEEE operations and the
//! results are the same bit for bit on every CPU (the stored outputs check it on the machine they
//! were made on); only the speed differs.

/// Runs `f` compiled for the best instruction set the CPU offers (AVX2 + FMA where present,
/// detected once by `pulp`), passing the lane count that suits its registers (8 with 256-bit f64
/// vectors, else 4). The kernel's arithmetic is the same IEEE operations either way (no FMA
/// contraction), so the results are bitwise identical on every CPU.
#[inline(always)]
pub fn with_best_simd<R, F: LanesOp<Output = R>>(f: F) -> R {
    struct Op<F>(F);
    impl<F: LanesOp> pulp::WithSimd for Op<F> {
        type Output = F::Output;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
            if S::F64_LANES >= 4 {
                self.0.run::<8>()
            } else {
                self.0.run::<4>()
            }
        }
    }
    pulp::Arch::new().dispatch(Op(f))
}

/// Work generic over the kernel's lane count (see [`with_best_simd`]).
pub trait LanesOp {
    /// What the work returns.
    type Output;
    /// Runs with `L` speeds per kernel batch.
    fn run<const L: usize>(self) -> Self::Output;
}

/// Work with no lane count (the time integrators), run by [`with_best_isa`].
pub trait IsaOp {
    /// What the work returns.
    type Output;
    /// Does the work. Mark it `#[inline(always)]`, and what it calls down to the arithmetic, so
    /// that it is compiled into the dispatched copy (a closure would stay a baseline function).
    fn run(self) -> Self::Output;
}

/// Runs `op` compiled for the best instruction set the CPU offers (as [`with_best_simd`]; measured
/// on the reference run-up with dop853, 20001 samples: 2.10 → 1.6 ms).
#[inline(always)]
pub fn with_best_isa<O: IsaOp>(op: O) -> O::Output {
    struct Run<O>(O);
    impl<O: IsaOp> pulp::WithSimd for Run<O> {
        type Output = O::Output;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
            self.0.run()
        }
    }
    pulp::Arch::new().dispatch(Run(op))
}
