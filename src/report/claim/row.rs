//! One row of a reference file as written, and its checks against the section and quantity
//! that make it a [`Claim`] (`report::claim`).

use super::*;
use serde::Deserialize;
use toml::Spanned;

/// One row of a reference file as written (every key of every section; the section's
/// quantity type decides which names are valid, [`Row::into_claim`] which keys apply).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Row<Q> {
    pub(super) quantity: Spanned<Q>,
    #[serde(default, deserialize_with = "de_target")]
    target: Option<Target>,
    #[serde(default)]
    n: Option<f64>,
    #[serde(default)]
    n_ref: Option<f64>,
    #[serde(default)]
    side: Option<Side>,
    #[serde(default)]
    trapping: Option<Trapping>,
    #[serde(default)]
    cascade: Option<Cascade>,
    #[serde(default)]
    aspect: Option<f64>,
    #[serde(default)]
    threshold: Option<f64>,
    #[serde(default)]
    what: Option<SubWhat>,
    #[serde(default)]
    at: Option<f64>,
    #[serde(default)]
    sw_max: Option<f64>,
    #[serde(default)]
    gap: Option<GapMeasure>,
    #[serde(default)]
    model: Option<Model>,
    #[serde(default)]
    consolidate: Option<Consolidation>,
    #[serde(default)]
    window: Option<u32>,
    #[serde(default)]
    walls: Option<crate::mechanics::WallForces>,
    #[serde(default)]
    value: Option<f64>,
    #[serde(default)]
    value_hi: Option<f64>,
    #[serde(default)]
    range: Option<[f64; 2]>,
    #[serde(default)]
    direction: Option<Direction>,
    #[serde(default)]
    origin: Option<Origin>,
    #[serde(default)]
    text: Option<String>,
    condition: String,
    source: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFile {
    #[serde(default)]
    pub(super) note: Option<String>,
    #[serde(default)]
    pub(super) reference: Vec<Row<HydQuantity>>,
    #[serde(default)]
    pub(super) mechanics: Vec<Row<MechQuantity>>,
    #[serde(default)]
    pub(super) pendular: Vec<Row<PenQuantity>>,
}

/// The keys a section's claims may carry (besides quantity, condition and source).
fn allowed_keys(domain: Domain) -> &'static [&'static str] {
    match domain {
        Domain::Hydraulic => &[
            "target",
            "n",
            "n_ref",
            "side",
            "trapping",
            "cascade",
            "aspect",
            "threshold",
            "what",
            "at",
            "value",
            "value_hi",
            "origin",
            "text",
        ],
        Domain::Mechanics => &[
            "trapping",
            "n",
            "at",
            "sw_max",
            "gap",
            "consolidate",
            "window",
            "walls",
            "value",
            "range",
            "direction",
            "origin",
            "text",
        ],
        Domain::Pendular => &[
            "trapping",
            "n",
            "model",
            "at",
            "sw_max",
            "gap",
            "range",
            "value",
            "direction",
            "origin",
            "text",
        ],
    }
}

impl<Q: Copy> Row<Q> {
    /// Checks the keys against the claim's quantity and builds it.
    pub(super) fn into_claim(self, quantity: Quantity, line: usize) -> Result<Claim, ClaimError> {
        let domain = quantity.domain();
        let present = [
            ("target", self.target.is_some()),
            ("n", self.n.is_some()),
            ("n_ref", self.n_ref.is_some()),
            ("side", self.side.is_some()),
            ("trapping", self.trapping.is_some()),
            ("cascade", self.cascade.is_some()),
            ("aspect", self.aspect.is_some()),
            ("threshold", self.threshold.is_some()),
            ("what", self.what.is_some()),
            ("at", self.at.is_some()),
            ("sw_max", self.sw_max.is_some()),
            ("gap", self.gap.is_some()),
            ("model", self.model.is_some()),
            ("consolidate", self.consolidate.is_some()),
            ("window", self.window.is_some()),
            ("walls", self.walls.is_some()),
            ("value", self.value.is_some()),
            ("value_hi", self.value_hi.is_some()),
            ("range", self.range.is_some()),
            ("direction", self.direction.is_some()),
            ("origin", self.origin.is_some()),
            ("text", self.text.is_some()),
        ];
        let name = quantity.name();
        let chi_gap = matches!(
            quantity,
            Quantity::Mechanics(MechQuantity::ChiGapMax | MechQuantity::GapLimitMax)
                | Quantity::Pendular(PenQuantity::ChiGapMax)
        );
        // The gap measure and the model choose among χ bins: chi_gap_max claims only.
        let not_here = |key: &str| (key == "gap" || key == "model") && !chi_gap;
        if let Some(&(key, _)) = present
            .iter()
            .find(|(k, is)| *is && (!allowed_keys(domain).contains(k) || not_here(k)))
        {
            return Err(ClaimError::KeyNotApplicable {
                key,
                section: domain.section(),
                quantity: name,
            });
        }
        let need = |ok: bool, key: &'static str| {
            if ok {
                Ok(())
            } else {
                Err(ClaimError::Missing {
                    quantity: name.clone(),
                    key,
                })
            }
        };
        if domain != Domain::Hydraulic {
            need(self.text.is_some(), "text")?;
            need(self.origin.is_some(), "origin")?;
        }
        if chi_gap {
            need(self.gap.is_some(), "gap")?;
        }
        if self.condition.trim().is_empty() {
            return Err(ClaimError::EmptyCondition {
                quantity: name.clone(),
            });
        }
        if let Quantity::Hydraulic(q) = quantity {
            need(self.value.is_some(), "value")?;
            match q {
                HydQuantity::Alpha => need(self.target.is_some(), "target")?,
                HydQuantity::ResidualSw => need(self.n.is_some(), "n")?,
                HydQuantity::DropSpan => {
                    need(self.n.is_some(), "n")?;
                    need(self.value_hi.is_some(), "value_hi")?
                }
                HydQuantity::Sigma => {
                    need(self.n.is_some(), "n")?;
                    need(self.target.is_some(), "target")?
                }
                HydQuantity::Bias => {
                    need(self.n.is_some() && self.n_ref.is_some(), "n and n_ref")?;
                    need(self.target.is_some(), "target")?
                }
                HydQuantity::RepresentativeN => {
                    need(self.target.is_some(), "target")?;
                    need(self.threshold.is_some(), "threshold")?
                }
                HydQuantity::SubAlpha => {
                    need(self.what.is_some() && self.at.is_some(), "what and at")?
                }
            }
        }
        let expected = match (self.value, self.value_hi, self.range) {
            (Some(v), None, None) => Expected::Value(v),
            (Some(v), Some(hi), None) => Expected::Interval(v, hi),
            (None, None, Some([lo, hi])) => {
                if self.direction.is_some() {
                    return Err(ClaimError::DirectionWithRange {
                        quantity: name.clone(),
                    });
                }
                Expected::Interval(lo, hi)
            }
            (None, _, None) => return Err(ClaimError::MissingValue { quantity: name }),
            _ => return Err(ClaimError::ValueAndRange { quantity: name }),
        };
        let source = Source::parse(&self.source)?;
        Ok(Claim {
            quantity,
            line,
            protocol: Protocol {
                side: self.side.unwrap_or(Side::Open),
                trapping: self.trapping.unwrap_or(Trapping::With),
                cascade: self.cascade.unwrap_or(Cascade::PerStep),
                aspect: self.aspect.unwrap_or(1.0),
            },
            n: self.n,
            n_ref: self.n_ref,
            target: self.target,
            threshold: self.threshold,
            what: self.what,
            at: self.at,
            sw_max: self.sw_max,
            gap: self.gap,
            model: self.model,
            consolidate: self.consolidate,
            window: self.window,
            walls: self.walls,
            expected,
            direction: self.direction.unwrap_or(match domain {
                Domain::Hydraulic => Direction::Near,
                _ => Direction::Below,
            }),
            origin: self.origin.unwrap_or(Origin::Thesis),
            text: self.text,
            condition: self.condition,
            source,
        })
    }
}
