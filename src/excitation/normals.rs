//! The standard normals a realisation consumes, in draw order (conventions.md §6): drawn from
//! its stream, given (subset simulation works on them directly, methods.md §3), or all zero (the
//! nominal realisation, which also counts the dimension).

use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::error::{Error, Result};

/// Where the standard normals of a realisation come from.
#[derive(Debug)]
pub enum NormalDraws<'a> {
    /// Drawn from a realisation's generator, in order.
    Stream(Box<ChaCha8Rng>),
    /// Given values, consumed in order.
    Given {
        /// The values.
        values: &'a [f64],
        /// How many have been consumed.
        used: usize,
    },
    /// Zeros (the nominal realisation), counting how many were consumed.
    Zeros {
        /// How many have been consumed.
        used: usize,
    },
}

impl<'a> NormalDraws<'a> {
    /// Given values, none consumed yet.
    pub fn given(values: &'a [f64]) -> Self {
        NormalDraws::Given { values, used: 0 }
    }

    /// The nominal realisation u = 0.
    pub fn zeros() -> Self {
        NormalDraws::Zeros { used: 0 }
    }

    /// The next `n` standard normals; an error if given values run out.
    pub fn take(&mut self, n: usize) -> Result<Vec<f64>> {
        match self {
            NormalDraws::Stream(rng) => Ok((0..n)
                .map(|_| StandardNormal.sample(rng.as_mut()))
                .collect()),
            NormalDraws::Given { values, used } => {
                let out = values.get(*used..*used + n).ok_or_else(|| {
                    Error::invalid(
                        "standard normals of the realisation",
                        values.len(),
                        format!("too few: at least {} are consumed", *used + n),
                    )
                })?;
                *used += n;
                Ok(out.to_vec())
            }
            NormalDraws::Zeros { used } => {
                *used += n;
                Ok(vec![0.0; n])
            }
        }
    }

    /// The generator, for draws that are not standard normals (random phases); `None` for
    /// given or zero normals.
    pub fn stream(&mut self) -> Option<&mut ChaCha8Rng> {
        match self {
            NormalDraws::Stream(rng) => Some(rng.as_mut()),
            _ => None,
        }
    }

    /// Normals consumed so far (`None` for a stream, which does not count).
    pub fn used(&self) -> Option<usize> {
        match self {
            NormalDraws::Stream(_) => None,
            NormalDraws::Given { used, .. } | NormalDraws::Zeros { used } => Some(*used),
        }
    }

    /// Checks that given values were all consumed (their number is the realisation's dimension).
    pub fn finish(&self) -> Result<()> {
        match self {
            NormalDraws::Given { values, used } if *used != values.len() => Err(Error::invalid(
                "standard normals of the realisation",
                values.len(),
                format!("the realisation consumes exactly {used}"),
            )),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn given_values_are_consumed_in_order_and_counted() {
        let v = [1.0, 2.0, 3.0];
        let mut d = NormalDraws::given(&v);
        assert_eq!(d.take(2).unwrap(), vec![1.0, 2.0]);
        assert!(d.finish().is_err());
        assert!(d.take(2).is_err());
        assert_eq!(d.take(1).unwrap(), vec![3.0]);
        assert!(d.finish().is_ok());
        let mut z = NormalDraws::zeros();
        z.take(4).unwrap();
        assert_eq!(z.used(), Some(4));
        assert!(z.stream().is_none());
    }
}
