//! Run-time choice of the vector instruction set for the hot loops of a passage.
//!
//! A kernel is written once as plain Rust over slices and defined with [`multiversioned!`],
//! which compiles it once per [`Simd`] level (inside a `#[target_feature]` function, so that
//! the inlined kernel is auto-vectorised for that level) and dispatches on the level it is
//! given. Rust never contracts a multiply and an add into an FMA on its own, and vector lanes
//! round like scalars, so every level gives the same bits (tested by the kernels' users).
//!
//! The arguments reach each compiled copy as function parameters, so a `&mut` keeps its
//! no-alias guarantee; a closure over captured references would lose it (measured: the span
//! update ran 1.7× slower that way).

/// A vector instruction set a kernel can run with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simd {
    /// The target's baseline (SSE2 on x86_64).
    Baseline,
    /// AVX2 (4 lanes of f64).
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// AVX-512F (8 lanes of f64).
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Simd {
    /// The widest level this CPU offers (detected once by the standard library, then cached).
    #[inline]
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Simd::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Simd::Avx2;
            }
        }
        Simd::Baseline
    }

    /// Every level this CPU offers, baseline first (for tests that compare their bits).
    pub fn available() -> Vec<Self> {
        #[allow(unused_mut)]
        let mut levels = vec![Simd::Baseline];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                levels.push(Simd::Avx2);
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                levels.push(Simd::Avx512);
            }
        }
        levels
    }
}

/// Defines `fn name(simd: Simd, args…) -> R` that runs the body compiled for `simd`, which must
/// be a level this CPU offers ([`Simd::detect`], [`Simd::available`]). The body is a plain
/// function of the arguments (no generics, no `self`).
macro_rules! multiversioned {
    ($(#[$attr:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$attr])*
        $vis fn $name(simd: $crate::numerics::simd::Simd, $($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn kernel($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            fn avx2($($arg: $ty),*) $(-> $ret)? {
                kernel($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f")]
            fn avx512($($arg: $ty),*) $(-> $ret)? {
                kernel($($arg),*)
            }
            match simd {
                // SAFETY: the caller passes a level this CPU offers (documented precondition).
                #[cfg(target_arch = "x86_64")]
                $crate::numerics::simd::Simd::Avx512 => unsafe { avx512($($arg),*) },
                // SAFETY: as above.
                #[cfg(target_arch = "x86_64")]
                $crate::numerics::simd::Simd::Avx2 => unsafe { avx2($($arg),*) },
                $crate::numerics::simd::Simd::Baseline => kernel($($arg),*),
            }
        }
    };
}
pub(crate) use multiversioned;
