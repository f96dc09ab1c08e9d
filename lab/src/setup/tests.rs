//! Tests of the set-up: fields, overrides, the permalink.

use super::*;

#[test]
fn every_builtin_parses_and_the_default_is_fig8() {
    for (name, text) in BUILTIN_SCENARIOS {
        assert!(
            Scenario::parse(&Source { name, text }).is_ok(),
            "{name} does not parse"
        );
    }
    let s = Setup::default();
    assert_eq!(s.scenario(), "fig8-roll-step");
    assert_eq!(s.scenario_toml().unwrap(), s.base_text());
    assert_eq!(s.to_query(), "v=1&scenario=fig8-roll-step");
}

#[test]
fn bad_values_are_rejected_and_the_last_valid_one_is_kept() {
    let mut s = Setup::default();
    s.set("mass", "0.5").unwrap();
    for bad in ["-1", "NaN", "abc", "inf", ""] {
        let e = s.set("mass", bad).unwrap_err().to_string();
        assert!(e.contains("mass"), "{bad}: {e}");
    }
    assert_eq!(s.get("mass"), "0.5");
    let e = s.set("mass", "-1").unwrap_err().to_string();
    assert!(e.contains("must be > 0"), "{e}");
    assert!(!e.contains("line"), "{e}");
    assert!(s.set("model", "lagrange-typo").is_err());
    assert!(s.set("nope", "1").is_err());
    assert!(s.set("roll_ki", "0.1").is_err(), "ki without kp");
}

#[test]
fn overrides_reach_the_scenario_file() {
    let mut s = Setup::default();
    s.set("mass", "0.5").unwrap();
    s.set("model", "lagrange").unwrap();
    s.set("roll_kp", "0.2").unwrap();
    s.set("roll_kd", "0.03").unwrap();
    s.set("iyy", "0.006").unwrap();
    s.set("random_torque", "0.0002").unwrap();
    s.set("seed", "7").unwrap();
    let text = s.scenario_toml().unwrap();
    let scn = Scenario::parse(&Source {
        name: "t",
        text: &text,
    })
    .unwrap();
    assert_eq!(scn.params.mass_kg(), 0.5);
    assert_eq!(scn.model, ModelKind::Lagrange);
    assert_eq!(scn.params.inertia_kg_m2().y, 0.006);
    let spec = scn.closed.as_ref().unwrap();
    assert_eq!(spec.base.angle[0].kp, 0.2);
    assert_eq!(spec.base.angle[0].kd, 0.03);
    assert!(spec.given[0] && !spec.given[1]);
    assert_eq!(spec.disturbances.iter().count(), 1);
    assert!(text.contains("seed = 7"), "{text}");
    // Back to auto-tuned.
    s.set("roll_kp", "").unwrap();
    assert_eq!(s.get("roll_kd"), "");
    let scn = Scenario::parse(&Source {
        name: "t",
        text: &s.scenario_toml().unwrap(),
    })
    .unwrap();
    assert!(!scn.closed.unwrap().given[0]);
}

#[test]
fn permalink_round_trip_and_rejections() {
    let mut s = Setup::default();
    s.set("scenario", "fig9-roll-step-perturbed").unwrap();
    s.set("mass", "0.52").unwrap();
    s.set("compare", "lagrange-printed").unwrap();
    s.set("roll_kp", "0.25").unwrap();
    s.set("alpha", "0.97").unwrap();
    let q = s.to_query();
    let (back, rejected) = Setup::from_query(&q);
    assert!(rejected.is_empty(), "{rejected:?}");
    assert_eq!(back, s);
    assert_eq!(back.compare(), Some(ModelKind::LagrangePrinted));

    let (back, rejected) =
        Setup::from_query("v=1&scenario=roll-step&mass=-3&foo=1&model=newton-euler&ixx=abc");
    assert_eq!(back.scenario(), "roll-step");
    assert_eq!(back.get("model"), "newton-euler");
    assert_eq!(rejected.len(), 3, "{rejected:?}");
    assert!(rejected.iter().any(|r| r.contains("mass")));
    assert!(rejected.iter().any(|r| r.contains("unknown field `foo`")));
    assert!(rejected.iter().any(|r| r.contains("ixx")));

    let (back, rejected) = Setup::from_query("v=99&mass=1");
    assert_eq!(back, Setup::default());
    assert!(rejected[0].contains("version 99"), "{rejected:?}");
    let (_, rejected) = Setup::from_query("mass=1");
    assert!(rejected[0].contains("no version"), "{rejected:?}");
}

#[test]
fn custom_files_round_trip_through_the_link() {
    let text = BUILTIN_SCENARIOS[2]
        .1
        .replace("duration = ", "duration = 1.5 # was ");
    let mut s = Setup::default();
    assert!(
        s.load_scenario_file("bad.toml", "dt = -1\nduration = 1\n")
            .is_err()
    );
    assert_eq!(s, Setup::default());
    s.load_scenario_file("mine.toml", &text).unwrap();
    assert_eq!(s.scenario(), CUSTOM);
    let (back, rejected) = Setup::from_query(&s.to_query());
    assert!(rejected.is_empty(), "{rejected:?}");
    assert_eq!(back, s);
    assert!(base64url_decode("***").is_err());
    for n in 0..10 {
        let data: Vec<u8> = (0..n).map(|i| (i * 37 + 5) as u8).collect();
        assert_eq!(base64url_decode(&base64url_encode(&data)).unwrap(), data);
    }
}

#[test]
fn open_loop_scenarios_have_no_controller_fields() {
    let mut s = Setup::default();
    s.set("scenario", "hover-open-loop").unwrap();
    let e = s.set("roll_kp", "1").unwrap_err().to_string();
    assert!(e.contains("open loop"), "{e}");
    s.set("mass", "0.47").unwrap();
}
