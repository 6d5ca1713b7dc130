//! The learning parameters of the network and their defaults.

use serde::{Deserialize, Serialize};

use super::error::ParamsError;

/// The parameters of a Fuzzy ARTMAP network (Carpenter et al. 1992 notation).
///
/// The defaults are those of the circle-in-the-square experiments of the 1992 paper:
/// conservative choice, fast learning, no baseline vigilance and a small positive match
/// tracking step, which together give the smallest network that learns the training set.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Choice parameter alpha > 0 of T_j = |I ^ w_j| / (alpha + |w_j|); default 0.001.
    ///
    /// Small values favour the category whose box already contains the input (the
    /// "conservative limit"), which keeps the category count low.
    pub alpha: f32,
    /// Learning rate beta in (0, 1] for recoding a committed category; default 1.0.
    ///
    /// 1.0 is fast learning. Below 1.0 the network is "fast-commit slow-recode": a new
    /// category still takes the input exactly, later updates move it by beta.
    pub beta: f32,
    /// Baseline vigilance rho_bar in [0, 1]; default 0.0.
    ///
    /// Each search starts from it; match tracking raises it within one search only.
    pub rho_bar: f32,
    /// Match tracking step epsilon in (-1, 1); default 0.001.
    ///
    /// After a wrong prediction the vigilance becomes |I ^ w_J| / |I| + epsilon. Positive
    /// is the original "MT+". A negative value gives "MT-" (Carpenter & Markuzon 1998),
    /// which tolerates inconsistent (identical input, different label) training cases.
    pub epsilon: f32,
    /// Upper bound on the number of categories; `None` (the default) means unbounded.
    ///
    /// A guard for untrusted training streams: contradictory data under MT+ commits a
    /// new category on every presentation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_categories: Option<usize>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            alpha: 0.001,
            beta: 1.0,
            rho_bar: 0.0,
            epsilon: 0.001,
            max_categories: None,
        }
    }
}

impl Params {
    /// These defaults with another baseline vigilance.
    pub fn with_vigilance(rho_bar: f32) -> Self {
        Params {
            rho_bar,
            ..Params::default()
        }
    }

    /// Checks every parameter against its documented range.
    pub fn validate(&self) -> Result<(), ParamsError> {
        let check = |name: &'static str, value: f32, ok: bool, range: &'static str| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(ParamsError { name, value, range })
            }
        };
        check("alpha", self.alpha, self.alpha > 0.0, "(0, inf)")?;
        check(
            "beta",
            self.beta,
            self.beta > 0.0 && self.beta <= 1.0,
            "(0, 1]",
        )?;
        check(
            "rho_bar",
            self.rho_bar,
            (0.0..=1.0).contains(&self.rho_bar),
            "[0, 1]",
        )?;
        check(
            "epsilon",
            self.epsilon,
            self.epsilon > -1.0 && self.epsilon < 1.0,
            "(-1, 1)",
        )?;
        if self.max_categories == Some(0) {
            return Err(ParamsError {
                name: "max_categories",
                value: 0.0,
                range: "at least 1",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_documented_ones_and_valid() {
        let p = Params::default();
        assert_eq!(
            (p.alpha, p.beta, p.rho_bar, p.epsilon),
            (0.001, 1.0, 0.0, 0.001)
        );
        assert_eq!(p.max_categories, None);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn out_of_range_parameters_are_named() {
        let bad = [
            Params {
                alpha: 0.0,
                ..Params::default()
            },
            Params {
                beta: 1.5,
                ..Params::default()
            },
            Params {
                rho_bar: -0.1,
                ..Params::default()
            },
            Params {
                epsilon: f32::NAN,
                ..Params::default()
            },
            Params {
                max_categories: Some(0),
                ..Params::default()
            },
        ];
        let names = ["alpha", "beta", "rho_bar", "epsilon", "max_categories"];
        for (p, name) in bad.iter().zip(names) {
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, name);
            assert!(e.to_string().contains(name));
        }
        let mt_minus = Params {
            epsilon: -0.001,
            ..Params::default()
        };
        assert!(mt_minus.validate().is_ok());
    }
}
