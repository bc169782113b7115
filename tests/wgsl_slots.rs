//! The kernel's parameter slots and outputs are those of the CPU: every `const S_<NAME>: u32 =
//! <n>u;` in shaders/common.wgsl is `params::Slot::<Name> as usize` (the name in
//! SCREAMING_SNAKE_CASE, with the trailing comment `section.key` of its `SlotInfo`),
//! `N_SLOTS` is `params::N_SLOTS`, and `N_QUANTITIES` is `model::QUANTITIES.len()`.

use flapsweep::core::model::QUANTITIES;
use flapsweep::core::params::{Slot, N_SLOTS};
use std::collections::BTreeMap;

/// `VoltagePP` → `VOLTAGE_P_P`, `AlphaMid` → `ALPHA_MID`.
fn screaming(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            out.push('_');
        }
        out.push(c.to_ascii_uppercase());
    }
    out
}

/// `const NAME: u32 = 12u; // comment` → (NAME, 12, comment).
fn u32_consts(src: &str) -> Vec<(String, u64, String)> {
    let mut out = Vec::new();
    for line in src.lines() {
        let Some(rest) = line.trim().strip_prefix("const ") else {
            continue;
        };
        let Some((name, rest)) = rest.split_once(':') else {
            continue;
        };
        let Some(rest) = rest.trim().strip_prefix("u32") else {
            continue;
        };
        let rest = rest
            .trim()
            .strip_prefix('=')
            .expect("const … = value")
            .trim();
        let (value, comment) = match rest.split_once("//") {
            Some((v, c)) => (v, c.trim().to_string()),
            None => (rest, String::new()),
        };
        let digits = value.trim().trim_end_matches(';').trim_end_matches('u');
        let v: u64 = digits
            .parse()
            .unwrap_or_else(|_| panic!("cannot read the value of {name}: {value:?}"));
        out.push((name.trim().to_string(), v, comment));
    }
    out
}

#[test]
fn wgsl_slot_numbers_match_params_slot() {
    let src = include_str!("../shaders/common.wgsl");
    let consts = u32_consts(src);
    let slots: BTreeMap<String, (u64, String)> = consts
        .iter()
        .filter_map(|(n, v, c)| {
            n.strip_prefix("S_")
                .map(|s| (s.to_string(), (*v, c.clone())))
        })
        .collect();
    assert_eq!(
        slots.len(),
        Slot::ALL.len(),
        "one `const S_…` per params::Slot: WGSL has {:?}",
        slots.keys().collect::<Vec<_>>()
    );
    for &s in Slot::ALL {
        let name = screaming(&format!("{s:?}"));
        let Some((v, comment)) = slots.get(&name) else {
            panic!("shaders/common.wgsl lacks `const S_{name}` for Slot::{s:?}");
        };
        assert_eq!(
            *v, s as u64,
            "S_{name} = {v} in WGSL but Slot::{s:?} = {}",
            s as usize
        );
        let info = s.info();
        assert_eq!(
            comment,
            &format!("{}.{}", info.section, info.name),
            "S_{name}'s comment names its spec key"
        );
    }
    let n = consts
        .iter()
        .find(|(n, _, _)| n == "N_SLOTS")
        .expect("N_SLOTS");
    assert_eq!(n.1 as usize, N_SLOTS);
}

#[test]
fn wgsl_quantity_count_matches_model() {
    let src = include_str!("../shaders/model.wgsl");
    let consts = u32_consts(src);
    let n = consts
        .iter()
        .find(|(n, _, _)| n == "N_QUANTITIES")
        .expect("shaders/model.wgsl declares N_QUANTITIES");
    assert_eq!(n.1 as usize, QUANTITIES.len());
    // The row the kernel writes: the axes, the quantities, `valid`.
    assert_eq!(flapsweep::backend::row_width(3), 3 + QUANTITIES.len() + 1);
}

#[test]
fn the_parser_reads_what_it_should() {
    let c = u32_consts("const S_AXIS: u32 = 37u; // model.axis\nconst X: f32 = 1.0;\n");
    assert_eq!(
        c,
        vec![("S_AXIS".to_string(), 37, "model.axis".to_string())]
    );
    assert_eq!(screaming("VoltagePP"), "VOLTAGE_P_P");
}
