//! Fleet-file errors name the key and what is wrong; good files load with defaults.
use comanip_fleet::parse;

const GOOD: &str = r#"
name = "two-bar"
[trajectory]
kind = "circle"
center = [0.0, 0.0, 0.55]
radius = 2.0
period = 60.0
[formation]
shape = [[1.2, 1.5708, 0.0]]
[[robot]]
platform = "unicycle"
height = 0.30
pose = [0.0, -0.6, 1.5708]
  [[robot.arm]]
  mount = [0.2, 0.0]
  links = [0.10, 0.35, 0.30, 0.10]
  q = [0.0, 0.6, -0.9, 0.3]
[[robot]]
name = "r2"
platform = "car-like"
height = 0.30
pose = [0.0, 0.6, 1.5708]
wheelbase = 0.5
max_steer = 0.6
  [[robot.arm]]
  mount = [0.2, 0.0]
  links = [0.10, 0.35, 0.30, 0.10]
  q = [0.0, 0.6, -0.9, 0.3]
"#;

fn expect_err(text: &str, key: &str, fragment: &str) {
    match parse(text) {
        Ok(_) => panic!("expected an error at {key}"),
        Err(e) => {
            assert_eq!(e.key, key, "wrong key in: {e}");
            assert!(
                e.message.contains(fragment),
                "message `{}` lacks `{fragment}`",
                e.message
            );
        }
    }
}

#[test]
fn good_file_loads_with_documented_defaults() {
    let f = parse(GOOD).unwrap();
    assert_eq!(f.name, "two-bar");
    assert_eq!(f.robot_names, ["r1", "r2"]);
    let c = &f.config;
    assert_eq!(c.n_robots, 2);
    assert_eq!(c.n_ee(), 2);
    assert_eq!(c.control.mode, comanip_core::ControlMode::Robust);
    assert_eq!(c.formation.weighting, comanip_core::Weighting::Midpoint);
    assert_eq!(c.formation.theta, comanip_core::ThetaMode::Tangent);
    assert_eq!(c.gains.k1[5], 0.5);
    assert_eq!(c.gains.k4, [1.0; 3]);
    assert_eq!(c.robots[1].wheelbase, 0.5);
    assert_eq!(f.step(), 0.01);
    assert_eq!(f.duration(), 180.0);
    assert!(f.warnings.is_empty(), "{:?}", f.warnings);
}

#[test]
fn every_reference_fleet_loads_without_warnings() {
    for name in comanip_fleet::REFERENCE_FLEETS {
        let f = comanip_fleet::load(&comanip_fleet::reference_fleet_path(
            std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")),
            name,
        ))
        .unwrap();
        assert_eq!(f.name, name);
        assert!(f.warnings.is_empty(), "{name}: {:?}", f.warnings);
    }
}

#[test]
fn bad_files_name_the_key() {
    expect_err(
        &GOOD.replace("\"car-like\"", "\"hovercraft\""),
        "robot[2].platform",
        "unknown platform \"hovercraft\"",
    );
    let three = GOOD.replace(
        "  q = [0.0, 0.6, -0.9, 0.3]\n\"#",
        "",
    ) + "  [[robot.arm]]\n  links = [0.1, 0.3, 0.3, 0.1]\n  [[robot.arm]]\n  links = [0.1, 0.3, 0.3, 0.1]\n";
    expect_err(&three, "robot[2].arm", "3 arms");
    expect_err(
        &GOOD.replacen("  links = [0.10, 0.35, 0.30, 0.10]\n", "", 1),
        "robot[1].arm[1].links",
        "missing",
    );
    expect_err(
        &GOOD.replacen(
            "links = [0.10, 0.35, 0.30, 0.10]",
            "links = [0.10, 0.35]",
            1,
        ),
        "robot[1].arm[1].links",
        "expected 4 numbers, got 2",
    );
    expect_err(
        &GOOD.replacen("[0.10, 0.35, 0.30, 0.10]", "[0.10, -0.35, 0.30, 0.10]", 1),
        "robot[1].arm[1].links[2]",
        "must be >= 0",
    );
    expect_err(
        &GOOD.replace(
            "[[1.2, 1.5708, 0.0]]",
            "[[1.2, 1.5708, 0.0], [1.0, 0.0, 0.0]]",
        ),
        "formation.shape",
        "M - 1 = 1",
    );
    expect_err(
        &GOOD.replace("[[1.2, 1.5708, 0.0]]", "[[0.0, 1.5708, 0.0]]"),
        "formation.shape[1] (d)",
        "must be > 0",
    );
    expect_err(
        &GOOD.replace("[[1.2, 1.5708, 0.0]]", "[[1.2, 1.5708, 1.6]]"),
        "formation.shape[1] (phi)",
        "|phi|",
    );
    expect_err(
        &GOOD.replace("wheelbase = 0.5\n", ""),
        "robot[2].wheelbase",
        "missing",
    );
    expect_err(
        &GOOD.replace("max_steer = 0.6", "max_steer = 2.0"),
        "robot[2].max_steer",
        "(0, pi/2)",
    );
    expect_err(
        &GOOD.replace("kind = \"circle\"", "kind = \"spiral\""),
        "trajectory.kind",
        "unknown kind",
    );
    expect_err(
        &GOOD.replace("period = 60.0", "period = -1.0"),
        "trajectory.period",
        "must be > 0",
    );
    expect_err(
        &GOOD.replace("period = 60.0", "period = \"slow\""),
        "trajectory.period",
        "expected a number, got string",
    );
    expect_err(
        &format!("{GOOD}\n[gains]\nk1 = [1.0, 2.0]\n"),
        "gains.k1",
        "expected 6 numbers, got 2",
    );
    expect_err(
        &format!("{GOOD}\n[gains]\nk3 = -1.0\n"),
        "gains.k3",
        "must be >= 0",
    );
    expect_err(
        &format!("{GOOD}\n[control]\nmode = \"fast\"\n"),
        "control.mode",
        "unknown mode \"fast\"",
    );
    expect_err(
        &GOOD.replace(
            "height = 0.30\npose = [0.0, 0.6",
            "height = -0.30\npose = [0.0, 0.6",
        ),
        "robot[2].height",
        "must be >= 0",
    );
    expect_err("name = 3", "name", "expected a string");
    expect_err("robot = [", "", "TOML syntax");
    expect_err("name = \"x\"\n", "robot", "missing");
    // A single single-arm robot has M = 1.
    let one = GOOD
        .split("[[robot]]\nname = \"r2\"")
        .next()
        .unwrap()
        .to_string();
    expect_err(
        &one.replace("[[1.2, 1.5708, 0.0]]", "[]"),
        "robot",
        "at least 2 end-effectors",
    );
}

#[test]
fn more_robots_than_the_capacity() {
    let mut text = String::from("[formation]\nshape = []\n");
    for _ in 0..=comanip_core::MAX_ROBOTS {
        text.push_str(
            "[[robot]]\nplatform = \"unicycle\"\n  [[robot.arm]]\n  links = [0.1, 0.3, 0.3, 0.1]\n",
        );
    }
    expect_err(&text, "robot", "exceed the capacity of 16");
}

#[test]
fn nan_and_unknown_keys() {
    expect_err(
        &GOOD.replace("radius = 2.0", "radius = nan"),
        "trajectory.radius",
        "finite",
    );
    let f = parse(&GOOD.replace("radius = 2.0", "radius = 2.0\nradious = 3.0")).unwrap();
    assert_eq!(f.warnings, ["trajectory.radious: unknown key (ignored)"]);
}

#[test]
fn tight_figure_eight_warns_for_car_like_robots() {
    let tight = GOOD
        .replace("kind = \"circle\"", "kind = \"figure-eight\"")
        .replace("radius = 2.0", "radius = 0.5");
    let f = parse(&tight).unwrap();
    assert_eq!(f.warnings.len(), 1, "{:?}", f.warnings);
    assert!(
        f.warnings[0].contains("robot \"r2\" (car-like)"),
        "{}",
        f.warnings[0]
    );
    assert!(parse(GOOD).unwrap().warnings.is_empty());
}

#[test]
fn lists_of_gains_are_kept_per_component() {
    let f = parse(&format!(
        "{GOOD}\n[gains]\nk1 = [1, 2, 3, 4, 5, 6]\nk4 = [1.0, 2.0, 3.0]\n"
    ))
    .unwrap();
    assert_eq!(&f.config.gains.k1[..6], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    assert_eq!(f.config.gains.k4, [1.0, 2.0, 3.0]);
    use comanip_core::ParamId;
    assert!(!f.is_broadcast(ParamId::K1) && f.is_broadcast(ParamId::K2));
    assert!(f.is_broadcast(ParamId::K3) && !f.is_broadcast(ParamId::K4));
}
