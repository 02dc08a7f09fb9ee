//! The track step's interleaved kernels compiled for the CPU's vector unit.
//!
//! The release binary targets baseline x86-64 (SSE2), so that it runs on every node of a
//! cluster; the interleaved kernels of cases in lock step ([`super::track`]) work on rows
//! of up to 8 values, which AVX2 handles in two registers instead of four. [`dispatch`]
//! runs a closure compiled for the best instruction set the CPU has (faer's `pulp`, which
//! detects it at run time, once). The kernels it calls are `#[inline(always)]` so that
//! they are compiled inside it.
//!
//! The results do not depend on the instruction set: every kernel does the same
//! multiplications and additions in the same order, each rounded (Rust never fuses a
//! multiply and an add into an FMA unless asked), so a case gives the same bits on a CPU
//! with or without AVX2, alone or in a batch (tests/lockstep.rs).

/// Runs `op` compiled for the best vector instruction set of this CPU. Its `with_simd`
/// must be `#[inline(always)]` (a closure would not do: it is compiled on its own, for the
/// baseline, and only called from the dispatched function).
#[inline(always)]
pub fn dispatch<Op: pulp::WithSimd>(op: Op) -> Op::Output {
    pulp::Arch::new().dispatch(op)
}

/// Implements [`pulp::WithSimd`] for a struct of borrowed arguments with the body given,
/// `#[inline(always)]`, so that [`dispatch`] compiles the body for the CPU.
macro_rules! kernel {
    ($name:ident<$($lt:lifetime),+> { $($field:ident: $ty:ty),* $(,)? } => $body:block) => {
        struct $name<$($lt),+> {
            $($field: $ty),*
        }
        impl<$($lt),+> pulp::WithSimd for $name<$($lt),+> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _simd: S) {
                let $name { $($field),* } = self;
                $body
            }
        }
    };
}
pub(crate) use kernel;
