//! The recording of `sil run --json` goes through the schema crate's types: a real case
//! written and read back is the same record, it carries the controller parameters in force
//! (the ego's footprint included), and every member the PIL host reads is there under its
//! name.

use sil::config::{system_config, Config, SensorSet, System};
use sil::engine::{controller_params, run_case, with_ego_shape, Harness, Transport};
use sil::model::scenarios::{scenarios, Case, Variation};
use sil::report::timeline::{run_record, Timeline};
use sil::schema::RunRecord;

fn recorded(transport: Transport, cfg: &Config) -> RunRecord {
    let case = Case {
        scenario: scenarios(cfg)[20],
        variation: Variation {
            ego_kph: 60.0,
            opp_kph: 40.0,
            impact_pct: 25.0,
        },
        encounter: sil::model::scenarios::Encounter::Paper,
    };
    let sys = system_config(SensorSet::Min, System::TwoStage, Some(1.25));
    let h = Harness::new(cfg, sys).unwrap().over(transport);
    let mut tl = Timeline::default();
    let outcome = run_case(&h, &case, None, &mut tl).unwrap();
    let (events, snapshots) = tl.finish(&outcome);
    run_record(&h, &case, &outcome, &events, &snapshots)
}

#[test]
fn a_run_record_reads_back_identically() {
    for transport in [Transport::Direct, Transport::Can] {
        let r = recorded(transport, &Config::default());
        let text = serde_json::to_string_pretty(&r).unwrap();
        let back: RunRecord = serde_json::from_str(&text).unwrap();
        assert_eq!(back, r);
        assert_eq!(back.outcome.bus.is_some(), transport == Transport::Can);
        assert!(back.crashed() && back.impact_kph.is_some());
    }
}

#[test]
fn the_record_holds_the_parameters_in_force_with_the_worlds_car() {
    let mut cfg = Config::default();
    cfg.vehicles.car.length_m = 4.8;
    cfg.vehicles.car.width_m = 1.9;
    let r = recorded(Transport::Direct, &cfg);
    let expected = with_ego_shape(controller_params(&r.configuration), &cfg.vehicles.car);
    assert_eq!(r.params, expected);
    assert_eq!((r.params.ego_length, r.params.ego_width), (4.8, 1.9));
    assert_eq!(r.params.partial.ttc_threshold, 1.25);
}

#[test]
fn every_member_the_pil_host_reads_is_there() {
    let v = serde_json::to_value(recorded(Transport::Can, &Config::default())).unwrap();
    let scenario = &v["case"]["scenario"];
    assert_eq!(scenario["id"], 21);
    assert_eq!(scenario["use_case"], "scp_ld_one_way");
    assert_eq!(scenario["opponent"], "car");
    let c = &v["configuration"];
    assert_eq!(
        (&c["sensor_set"], &c["system"], &c["ttc_threshold_s"]),
        (&"min".into(), &"two_stage".into(), &1.25.into())
    );
    assert!(v["outcome"]["contact"].is_object());
    for key in ["events", "impact_kph", "snapshots", "params"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
}
