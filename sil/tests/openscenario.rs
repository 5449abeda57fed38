//! OpenSCENARIO export and import: every exported case reads back as the same case and runs
//! to the identical outcome (contact, severities, trigger times, end) on a sample covering all
//! 35 scenarios and every encounter family; the catalogue with its distribution gives every
//! case of Table V; files outside the subset are refused by element; a hand-written file
//! imports.

use sil::config::{system_config, Config, SensorSet, System};
use sil::engine::{run_case, Harness, NoObserver};
use sil::model::config::ObstructionKind;
use sil::model::openscenario::import::{distribution, import, ImportError};
use sil::model::openscenario::xosc::{case_files, distribution_document};
use sil::model::scenarios::{cases, lists, scenarios, variations, Case, Encounter};

/// The encounters of the sample, cycled over the scenarios.
fn encounters() -> [Encounter; 6] {
    [
        Encounter::Gap { pet_s: 1.0 },
        Encounter::Gap { pet_s: -0.7 },
        Encounter::Yield {
            decel_mps2: 4.0,
            stop_gap_m: 1.5,
        },
        Encounter::Clutter { pet_s: 0.8 },
        Encounter::ParkedOncoming {
            gap_m: 1.0,
            meet_s: 1.3,
        },
        Encounter::Yield {
            decel_mps2: 2.5,
            stop_gap_m: 0.5,
        },
    ]
}

/// Per scenario: two paper variations (the first and one in the middle of the lists) and
/// one other encounter: 105 cases.
fn sample(cfg: &Config) -> Vec<Case> {
    let all = cases(cfg);
    let mut out = Vec::new();
    for (i, sc) in scenarios(cfg).iter().enumerate() {
        let mine: Vec<&Case> = all.iter().filter(|c| c.scenario.id == sc.id).collect();
        let paper = [mine[0], mine[(7 * i + 3) % mine.len()]];
        out.extend(paper.iter().map(|c| **c));
        out.push(Case {
            encounter: encounters()[i % encounters().len()],
            ..*mine[(5 * i + 11) % mine.len()]
        });
    }
    out
}

fn round_trip(case: &Case, cfg: &Config) -> Case {
    let files = case_files(case, cfg, "case.xodr");
    let back = import(&files.xosc, cfg, &[])
        .unwrap_or_else(|e| panic!("{case:?} does not read back: {e}\n{}", files.xosc));
    assert_eq!(back.contact_time_s, cfg.world.contact_time_s, "{case:?}");
    back.case
}

#[test]
fn export_then_import_gives_the_same_case_and_the_identical_outcome() {
    let cfg = Config::default();
    let harnesses: Vec<Harness> = [
        system_config(SensorSet::Min, System::Aeb, None),
        system_config(SensorSet::Mid, System::TwoStage, Some(1.5)),
    ]
    .into_iter()
    .map(|sys| Harness::new(&cfg, sys).expect("harness"))
    .collect();
    let sample = sample(&cfg);
    let mut ids: Vec<u32> = sample.iter().map(|c| c.scenario.id).collect();
    ids.dedup();
    assert_eq!(ids.len(), 35, "the sample covers every scenario");
    let mut triggered = 0;
    for case in &sample {
        let back = round_trip(case, &cfg);
        assert_eq!(&back, case, "the case reads back bit for bit");
        for h in &harnesses {
            let a = run_case(h, case, None, &mut NoObserver).expect("original runs");
            let b = run_case(h, &back, None, &mut NoObserver).expect("imported runs");
            assert_eq!(a, b, "{case:?}: outcome, trigger times and KPIs");
            triggered +=
                usize::from(a.partial_trigger_s.is_some() || a.emergency_trigger_s.is_some());
        }
    }
    // The comparison is of runs that brake, not only of idle ones.
    assert!(triggered > 50, "{triggered} runs triggered a stage");
}

#[test]
fn the_catalogue_and_its_distribution_give_every_case_of_table_v() {
    let cfg = Config::default();
    let mut n = 0;
    let all = cases(&cfg);
    for sc in scenarios(&cfg) {
        let l = lists(&cfg, sc.opponent);
        let first = Case {
            scenario: sc,
            variation: variations(l)[0],
            encounter: Encounter::Paper,
        };
        let files = case_files(&first, &cfg, "s.xodr");
        let dist = distribution(&distribution_document(l, "s.xosc").document()).expect("reads");
        assert_eq!(dist.scenario_file, "s.xosc");
        let expected: Vec<&Case> = all.iter().filter(|c| c.scenario.id == sc.id).collect();
        let combos = dist.combinations();
        assert_eq!(combos.len(), expected.len());
        for (values, want) in combos.iter().zip(expected) {
            let got = import(&files.xosc, &cfg, values).expect("imports");
            assert_eq!(&got.case, want, "{values:?}");
            n += 1;
        }
    }
    assert_eq!(n, 4175);
}

fn refused(text: &str) -> ImportError {
    import(text, &Config::default(), &[]).expect_err("refused")
}

fn exported() -> String {
    let cfg = Config::default();
    case_files(&cases(&cfg)[600], &cfg, "c.xodr").xosc
}

#[test]
fn files_outside_the_subset_are_refused_naming_the_element() {
    let text = exported();
    let global = text.replace(
        "<Actions>",
        "<Actions><GlobalAction><EnvironmentAction/></GlobalAction>",
    );
    let e = refused(&global).to_string();
    assert!(e.contains("Init/Actions/GlobalAction"), "{e}");
    let lane = text.replacen(
        "<WorldPosition x=\"0\"",
        "<LanePosition roadId=\"1\" laneId=\"-1\" s=\"3\"/><WorldPosition x=\"0\"",
        1,
    );
    let e = refused(&lane).to_string();
    assert!(e.contains("Position/LanePosition"), "{e}");
    let truck = text.replacen("vehicleCategory=\"car\"", "vehicleCategory=\"truck\"", 1);
    let e = refused(&truck).to_string();
    assert!(
        e.contains("ScenarioObject[Ego]/Vehicle[car]") && e.contains("truck"),
        "{e}"
    );
    let relative = text.replacen(
        "<AbsoluteTargetSpeed",
        "<RelativeTargetSpeed entityRef=\"Opponent\" value=\"0\" speedTargetValueType=\"delta\" continuous=\"false\"/><AbsoluteTargetSpeed",
        1,
    );
    let e = refused(&relative).to_string();
    assert!(e.contains("SpeedActionTarget/RelativeTargetSpeed"), "{e}");
    let e = refused(&text.replace("EgoSpeedKph / 3.6}", "EgoSpeedKph / 3.6 + sin(1)}")).to_string();
    assert!(e.contains("Private[Ego]") && e.contains("sin"), "{e}");
    let e = refused("<OpenSCENARIO><Catalog/></OpenSCENARIO>").to_string();
    assert!(e.contains("OpenSCENARIO/Catalog"), "{e}");
    assert!(matches!(refused("<OpenSCENARIO>"), ImportError::Xml(_)));
    let no_ego = text.replace("\"Ego\"", "\"Car1\"");
    let e = refused(&no_ego).to_string();
    assert!(e.contains("vehicle named `Ego`"), "{e}");
}

#[test]
fn a_hand_written_file_imports_as_the_case_its_numbers_imply() {
    let cfg = Config::default();
    let text = include_str!("data/hand_written.xosc");
    let got = import(text, &cfg, &[]).expect("imports");
    let c = got.case;
    assert_eq!(c.scenario.id, 2, "its building is scenario 2's");
    assert_eq!(c.encounter, Encounter::Paper);
    // Its numbers are rounded to 0.1 mm and 0.1 mm/s: the case is theirs, not exactly round.
    assert!((c.variation.ego_kph - 50.0).abs() < 1e-3, "{c:?}");
    assert!((c.variation.opp_kph - 30.0).abs() < 1e-3, "{c:?}");
    assert!((c.variation.impact_pct - 25.0).abs() < 0.01, "{c:?}");
    // Its start is 5 s from the crossing: the contact time it implies.
    assert_eq!(got.contact_time_s, 5.0);
}

/// `text` without the element that starts with `open` (up to its `close`).
fn cut(text: &str, open: &str, close: &str) -> String {
    let start = text.find(open).expect("the element");
    let end = start + text[start..].find(close).expect("its end") + close.len();
    format!("{}{}", &text[..start], &text[end..])
}

#[test]
fn a_file_without_an_obstruction_is_the_open_crossing() {
    let cfg = Config::default();
    let text = include_str!("data/hand_written.xosc");
    let open = cut(text, "<ScenarioObject name=\"House\">", "</ScenarioObject>");
    let open = cut(&open, "<Private entityRef=\"House\">", "</Private>");
    let c = import(&open, &cfg, &[]).expect("imports").case;
    assert_eq!(c.scenario.obstruction, ObstructionKind::None);
    assert_eq!(c.scenario.id, 0, "no paper scenario is open");
    // The same vehicles and speeds as with the house.
    assert!((c.variation.ego_kph - 50.0).abs() < 1e-3, "{c:?}");
}

#[test]
fn the_geometry_decides_a_declared_parameter_that_disagrees_with_it() {
    let cfg = Config::default();
    let case = Case {
        encounter: Encounter::Gap { pet_s: 1.0 },
        ..cases(&cfg)[40]
    };
    let text = case_files(&case, &cfg, "c.xodr").xosc;
    let wrong = text.replace(
        "name=\"GapPetS\" parameterType=\"double\" value=\"1\"",
        "name=\"GapPetS\" parameterType=\"double\" value=\"1.5\"",
    );
    assert_ne!(wrong, text);
    let got = import(&wrong, &cfg, &[]).expect("imports").case;
    let Encounter::Gap { pet_s } = got.encounter else {
        panic!("{got:?}");
    };
    assert!(
        (pet_s - 1.0).abs() < 1e-9,
        "the start positions' PET: {pet_s}"
    );
    // Parked rows that are no configured scenario's are refused by their vehicle.
    let parked = case_files(&cases(&cfg)[0], &cfg, "c.xodr").xosc;
    let moved = parked.replacen("x=\"2.825\"", "x=\"3.825\"", 1);
    assert_ne!(moved, parked);
    let e = import(&moved, &cfg, &[]).expect_err("refused").to_string();
    assert!(
        e.contains("ScenarioObject[Parked_") && e.contains("parked rows of no configured scenario"),
        "{e}"
    );
}

#[test]
fn every_encounter_on_a_seventh_of_table_v_reads_back_bit_for_bit() {
    let cfg = Config::default();
    let mut n = 0;
    // Every seventh case (7 is prime to the lists' lengths 5 and 3): all 35 scenarios, every
    // speed and impact location of the lists.
    let some: Vec<Case> = cases(&cfg).into_iter().step_by(7).collect();
    let mut ids: Vec<u32> = some.iter().map(|c| c.scenario.id).collect();
    ids.dedup();
    assert_eq!(ids.len(), 35);
    for pct in [0.0, 25.0, 50.0, 75.0, 100.0] {
        assert!(some.iter().any(|c| c.variation.impact_pct == pct), "{pct}");
    }
    for base in some {
        for encounter in std::iter::once(Encounter::Paper).chain(encounters()) {
            let case = Case { encounter, ..base };
            assert_eq!(round_trip(&case, &cfg), case);
            n += 1;
        }
    }
    assert_eq!(n, 597 * 7);
}
