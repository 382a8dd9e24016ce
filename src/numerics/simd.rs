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

/// A vector instruction set this CPU offers, for a kernel to run with: a token that only
/// [`Simd::detect`], [`Simd::available`] and [`Simd::baseline`] make, so that no caller can ask a
/// kernel for instructions the CPU lacks (the `unsafe` dispatch of [`multiversioned!`] rests on
/// it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Simd(Level);

/// The levels behind [`Simd`] (its field is private to this module: a [`Simd`] holds only a
/// level the CPU offers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Level {
    /// The target's baseline (SSE2 on x86_64).
    Baseline,
    /// AVX2 (4 lanes of f64).
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// AVX-512F (8 lanes of f64; its compiled copy also uses the AVX2 and FMA it implies).
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Simd {
    /// The target's baseline, which every CPU of the target offers.
    pub fn baseline() -> Self {
        Simd(Level::Baseline)
    }

    /// The widest level this CPU offers (detected once by the standard library, then cached).
    #[inline]
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            // `enable = "avx512f"` also enables the AVX2 and FMA it implies: all are required
            if has!("avx512f") && has!("avx2") && has!("fma") {
                return Simd(Level::Avx512);
            }
            if has!("avx2") {
                return Simd(Level::Avx2);
            }
        }
        Simd::baseline()
    }

    /// Every level this CPU offers, baseline first, up to [`detect`](Self::detect)'s (for tests
    /// that compare their bits).
    pub fn available() -> Vec<Self> {
        #[allow(unused_mut)]
        let mut levels = vec![Simd::baseline()];
        #[cfg(target_arch = "x86_64")]
        match Simd::detect().0 {
            Level::Avx512 => levels.extend([Simd(Level::Avx2), Simd(Level::Avx512)]),
            Level::Avx2 => levels.push(Simd(Level::Avx2)),
            Level::Baseline => {}
        }
        levels
    }

    /// The level, for [`multiversioned!`]'s dispatch.
    #[inline(always)]
    pub(crate) fn level(self) -> Level {
        self.0
    }
}

/// Defines `fn name(simd: Simd, args…) -> R` that runs the body compiled for `simd` (a level this
/// CPU offers, as every [`Simd`] is). The body is a plain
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
            match simd.level() {
                // SAFETY: a `Simd` holds only a level this CPU offers (only `Simd::detect` makes
                // this one, after detecting AVX-512F, AVX2 and FMA).
                #[cfg(target_arch = "x86_64")]
                $crate::numerics::simd::Level::Avx512 => unsafe { avx512($($arg),*) },
                // SAFETY: as above (made after detecting AVX2).
                #[cfg(target_arch = "x86_64")]
                $crate::numerics::simd::Level::Avx2 => unsafe { avx2($($arg),*) },
                $crate::numerics::simd::Level::Baseline => kernel($($arg),*),
            }
        }
    };
}
pub(crate) use multiversioned;
