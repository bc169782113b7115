//! The label table: each parameter slot ([`Slot`]) and each output quantity ([`QUANTITIES`])
//! with the symbol the papers write for it (α_mid, C_η, Φ, x̂0 …), its unit and a plain name.
//! Every figure's axis, colour bar and legend takes its text from here, and so does a Zarr
//! store's `long_name`.
//!
//! Symbols are written with `_{…}` for a subscript (`α_{mid}`): a figure sets it as a
//! subscript, [`plain`] writes it as `α_mid` for plain text.

use crate::core::outputs::QUANTITIES;
use crate::core::params::{Slot, SLOTS};

/// What a figure or a store says about one parameter or output.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Label {
    /// The papers' symbol, `_{…}` marking a subscript; empty for a choice (a model option).
    pub symbol: &'static str,
    /// The unit, as the slot and quantity tables give it (`deg`, `N m`, `m^2/s`; empty: none).
    pub unit: &'static str,
    /// A plain name: the key without its unit suffix, in words (`stroke amplitude`).
    pub name: String,
}

impl Label {
    /// `stroke amplitude Φ`: the plain name and the symbol in plain text (a Zarr `long_name`).
    pub fn long_name(&self) -> String {
        if self.symbol.is_empty() {
            self.name.clone()
        } else {
            format!("{} {}", self.name, plain(self.symbol))
        }
    }
}

/// The symbol of a slot, as the papers write it (SD02, CH10, Berman & Wang 2007, MFI).
/// The match is exhaustive: a new slot does not build without its symbol.
pub const fn slot_symbol(s: Slot) -> &'static str {
    use Slot::*;
    match s {
        Density => "ρ",
        Viscosity => "ν",
        WingLength => "R",
        MeanChord => "c̄",
        Family => "",
        Frequency => "n",
        StrokeAmplitude => "Φ",
        StrokeOffset => "φ_{0}",
        RotationAmplitude => "ψ_{m}",
        DeviationAmplitude => "Θ",
        DeviationPhase => "β_{θ}",
        DeviationOffset => "Θ_{0}",
        DeviationSlope => "k_{θ}",
        AlphaMid => "α_{mid}",
        RotationPhase => "τ_{rot}",
        StrokeShapeK => "K",
        RotationShapeCEta => "C_{η}",
        RotationDuration => "Δτ_{rot}",
        TipSpeed => "U_{t}",
        AngularVelocity => "ω",
        VoltagePP => "V_{pp}",
        ActuatorPhase => "φ_{V}",
        StrokeGain => "G_{φ}",
        RotationGain => "G_{ψ}",
        BodyRollRate => "p",
        BodyPitchRate => "q",
        BodyYawRate => "r",
        BodyVelocityX => "u",
        BodyVelocityY => "v",
        BodyVelocityZ => "w",
        BodyAngle => "χ_{0}",
        HingeX => "x_{h}",
        HingeY => "y_{h}",
        HingeZ => "z_{h}",
        Translational => "",
        Rotational => "",
        RotationalCoefficient => "C_{rot}",
        Axis => "x̂_{0}",
        AddedMass => "",
        Torque => "",
        RotationRate => "",
        Wings => "N_{w}",
        StrokePlaneAngle => "β",
        FlightSpeed => "V",
        ClimbAngle => "γ",
        LiftCoefficient0 => "c_{0}",
        LiftCoefficient1 => "c_{1}",
        DragCoefficient0 => "d_{0}",
        DragCoefficient1 => "d_{1}",
        AddedMassScale => "k_{am}",
        RotationalDragCoefficient => "C_{rd}",
        RotationalTheoryScale => "s_{th}",
    }
}

/// The symbols of the output quantities, by name ([`QUANTITIES`]; a test holds that each
/// quantity has one and that each entry names a quantity).
pub const QUANTITY_SYMBOLS: &[(&str, &str)] = &[
    ("lift_mean", "L̄"),
    ("thrust_mean", "T̄"),
    ("lateral_mean", "F̄_{y}"),
    ("force_xb_mean", "F̄_{xb}"),
    ("force_zb_mean", "F̄_{zb}"),
    ("vertical_force_mean", "F̄_{V}"),
    ("horizontal_force_mean", "F̄_{H}"),
    ("force_peak", "|F|_{max}"),
    ("roll_torque_mean", "M̄_{x}"),
    ("pitch_torque_mean", "M̄_{y}"),
    ("yaw_torque_mean", "M̄_{z}"),
    ("power_mean", "P̄"),
    ("omega_hat_peak", "ω̂_{max}"),
    ("reynolds", "Re"),
];

/// The plain name of a key: without its unit suffix, in words, with the words the papers use
/// for a few (`alpha_mid_deg` → `angle of attack at mid-stroke`).
fn plain_name(key: &str) -> String {
    const WORDS: &[(&str, &str)] = &[
        ("alpha_mid_deg", "mid-stroke angle of attack"),
        ("rotation_shape_c_eta", "rotation shape"),
        ("stroke_shape_k", "stroke shape"),
        ("omega_hat_peak", "peak rotation rate"),
        ("reynolds", "Reynolds number"),
        ("lift_mean", "mean lift"),
        ("thrust_mean", "mean thrust"),
        ("power_mean", "mean power"),
        ("force_peak", "peak force"),
        ("axis", "rotation axis"),
        ("voltage_pp_v", "drive voltage"),
    ];
    if let Some((_, w)) = WORDS.iter().find(|(k, _)| *k == key) {
        return w.to_string();
    }
    let mut base = key;
    for suffix in [
        "_deg_per_v",
        "_rad_s",
        "_deg_s",
        "_deg",
        "_hz",
        "_m_s",
        "_kg_m3",
        "_m2_s",
        "_v",
        "_m",
    ] {
        if let Some(s) = base.strip_suffix(suffix) {
            base = s;
            break;
        }
    }
    base.replace('_', " ")
}

/// The label of a slot.
pub fn slot(s: Slot) -> Label {
    let info = &SLOTS[s as usize];
    Label {
        symbol: slot_symbol(s),
        unit: info.unit,
        name: plain_name(info.name),
    }
}

/// The label of a parameter (a slot's key) or an output quantity by its name; `None` for
/// any other name (an expression, a derived column).
pub fn of(name: &str) -> Option<Label> {
    if let Some(i) = SLOTS.iter().position(|s| s.name == name) {
        return Some(slot(Slot::ALL[i]));
    }
    let q = QUANTITIES.iter().find(|q| q.name == name)?;
    let symbol = QUANTITY_SYMBOLS
        .iter()
        .find(|(n, _)| *n == name)
        .map_or("", |(_, s)| s);
    Some(Label {
        symbol,
        unit: q.unit,
        name: plain_name(q.name),
    })
}

/// A symbol in plain text: `α_{mid}` → `α_mid`.
pub fn plain(symbol: &str) -> String {
    let mut out = String::new();
    let mut rest = symbol;
    while let Some(i) = rest.find("_{") {
        out.push_str(&rest[..i]);
        let after = &rest[i + 2..];
        let j = after.find('}').unwrap_or(after.len());
        out.push('_');
        out.push_str(&after[..j]);
        rest = after.get(j + 1..).unwrap_or("");
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_quantity_has_a_symbol_and_every_symbol_a_quantity() {
        for q in QUANTITIES {
            let l = of(q.name).unwrap();
            assert!(!l.symbol.is_empty(), "{} has no symbol", q.name);
            assert_eq!(l.unit, q.unit);
        }
        for (n, _) in QUANTITY_SYMBOLS {
            assert!(QUANTITIES.iter().any(|q| q.name == *n), "{n}");
        }
    }

    #[test]
    fn labels_of_slots_and_plain_text() {
        let l = of("alpha_mid_deg").unwrap();
        assert_eq!((l.symbol, l.unit), ("α_{mid}", "deg"));
        assert_eq!(l.long_name(), "mid-stroke angle of attack α_mid");
        assert_eq!(of("stroke_amplitude_deg").unwrap().name, "stroke amplitude");
        assert_eq!(of("rotation_shape_c_eta").unwrap().symbol, "C_{η}");
        assert_eq!(plain("x̂_{0}"), "x̂_0");
        assert_eq!(of("family").unwrap().long_name(), "family");
        assert!(of("lift_mean/power_mean").is_none());
    }
}
