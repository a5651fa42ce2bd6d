//! `--model` with other models of the same schema: an open-loop unstable 4-state aircraft and a
//! 6-state one (the paper's model with a second elastic mode), through the whole pipeline.

use aeroservo::core::design::model::{Model, ELASTIC_TRANSPORT_TOML};
use aeroservo::core::design::pipeline::DesignInputs;
use aeroservo::report::{DesignChoice, Report};

#[test]
fn unstable_open_loop_model() {
    // Negative aeroelastic damping: A[3][3] = +0.986 instead of −0.986.
    let text = ELASTIC_TRANSPORT_TOML.replace("0.764, -0.986]]", "0.764, 1.2]]");
    let m = Model::from_toml_str(&text, "unstable.toml").unwrap();
    let r = Report::compute(&m, &DesignInputs::default(), DesignChoice::Both).unwrap();
    assert!(
        r.plant.poles.iter().any(|p| p.re > 0.0),
        "model should be unstable"
    );
    // The LQR stabilises it whatever the open loop does.
    let mf = r.model_following.as_ref().unwrap();
    assert!(mf.state_feedback_poles.iter().all(|p| p.re < 0.0));
    assert!(mf.robustness.nominal_stable);
    // The classical report states whether its loop is stable (and withholds τ_max if not).
    let c = r.classical.as_ref().unwrap();
    if !c.robustness.nominal_stable {
        assert!(c.robustness.tau_max_s.is_none());
    }
    assert!(r.to_text().contains("Classical design"));
}

#[test]
fn six_state_model() {
    let text = r#"
name = "six states"
states = ["x1", "x2", "x3", "x4", "x5", "x6"]
inputs = ["elevator", "canard"]
outputs = ["alpha", "q", "q_cockpit"]
feedback = ["q", "q_cockpit"]
followed = ["alpha", "q"]
A = [[-0.517, 3.85, 0.150, 4.24, 0, 0],
     [-9.39, -0.318, -0.523, -4.67, 0, 0],
     [0.0438, 0.0164, -0.0128, -2.06, 0, 0],
     [-0.0591, -0.0165, 0.764, -0.986, 0, 0],
     [0, 0, 0, 0, 0, 1],
     [0, 0, 0, 0, -121, -0.6]]
B = [[-292, -182], [-598, -424], [53.7, -31.2], [-38.4, 17.7], [0, 0], [20, -15]]
C = [[0.000480, -0.0000247, -0.0188, -0.02867, 0, 0],
     [0.00147, 0.00170, -0.0264, 0.0549, 0.001, 0],
     [-0.0222, -0.0213, -0.0372, 0.0687, 0, 0.003]]
"#;
    let m = Model::from_toml_str(text, "six.toml").unwrap();
    let r = Report::compute(&m, &DesignInputs::default(), DesignChoice::Both).unwrap();
    assert_eq!(r.plant.poles.len(), 6);
    // an 11 rad/s mode appears among the open-loop modes
    assert!(r.plant.modes.iter().any(|md| (md.wn - 11.0).abs() < 0.1));
    let mf = r.model_following.as_ref().unwrap();
    assert_eq!(mf.k.shape(), (2, 7));
    assert_eq!(mf.observer_poles.len(), 6);
    let j = r.to_json();
    assert!(j.pointer("/classical/robustness/sigma_min").is_some());
}
