//! The `artic` binary as an operator runs it: every exit code and every format.
//! (The lab's commands are tested in tools/lab/tests, articd's start-up checks
//! in daemon/articd/tests.)

use std::process::Output;

use artic_tests::cli::{code, repo, run, stderr, stdout, TempDir};

fn artic(args: &[&str]) -> Output {
    run(env!("CARGO_BIN_EXE_artic"), args)
}

/// The rule ids of `artic check --format json` output.
fn rules_in(out: &Output) -> Vec<String> {
    let v: serde_json::Value = serde_json::from_str(&stdout(out)).expect("check prints JSON");
    v["violations"]
        .as_array()
        .expect("violations")
        .iter()
        .map(|x| x["rule"].as_str().unwrap().to_string())
        .collect()
}

fn figure4() -> String {
    repo().join("config/kb/figure4.lp").display().to_string()
}

const BASE: &str = "angle(0). angle(180). #const granularity = 180. time(0..timemax). joint(1..2). isLinked(1,2). hasAngle(1,0,0). hasAngle(2,180,0). goal(2,0).";

#[test]
fn check_exit_codes_and_json() {
    let t = TempDir::new("check");
    let ok = artic(&["check", &figure4()]);
    assert_eq!(code(&ok), 0, "{}", stderr(&ok));
    assert_eq!(stdout(&ok).trim(), "consistent");

    let json = artic(&["check", &figure4(), "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&json)).unwrap();
    assert_eq!(v["consistent"], true);
    assert_eq!(v["violations"].as_array().unwrap().len(), 0);

    let bad = t.file("bad.lp", &format!("{BASE} isLinked(2,2)."));
    let out = artic(&["check", &bad, "--format", "json"]);
    assert_eq!(code(&out), 1);
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["consistent"], false);
    assert_eq!(v["violations"][0]["rule"], "c2");
    assert_eq!(v["violations"][0]["atoms"][0], "isLinked(2,2)");
    assert!(v["violations"][0]["message"].as_str().unwrap().ends_with('.'));

    let unparsable = t.file("broken.lp", "joint(1).\nfoo(1).");
    let out = artic(&["check", &unparsable]);
    assert_eq!(code(&out), 2);
    assert!(
        stderr(&out).contains("broken.lp:2:1: unknown predicate `foo/1`"),
        "{}",
        stderr(&out)
    );
    assert_eq!(code(&artic(&["check", "/nonexistent/kb.lp"])), 2);
    assert_eq!(code(&artic(&["check"])), 2, "usage error");
}

/// A KB violating each rule is reported with that rule id by the CLI.
#[test]
fn check_reports_every_rule() {
    let t = TempDir::new("rules");
    let cases: &[(&str, String)] = &[
        ("c1a", format!("{BASE} isLinked(0,1).")),
        ("c1b", format!("{BASE} isLinked(2,3).")),
        ("c2", format!("{BASE} isLinked(1,1).")),
        ("c3a", format!("{BASE} hasAngle(5,0,0).")),
        ("c3b", format!("{BASE} hasAngle(1,90,0).")),
        ("c3c", format!("{BASE} #const timemax = 1. hasAngle(1,0,4).")),
        ("c4a", format!("{BASE} goal(8,0).")),
        ("c4b", format!("{BASE} goal(1,90).")),
        ("c6", format!("{BASE} goal(2,180).")),
        ("c8", format!("{BASE} hasAngle(2,0,0).")),
        ("c9", BASE.replace("time(0..timemax).", "")),
        ("c10", BASE.replace("angle(0).", "")),
        ("c13", BASE.replace("angle(180).", "")),
        ("c14", format!("{BASE} angle(45).")),
        ("k1", format!("{BASE} joint(4).")),
        (
            "k2",
            format!("{BASE} joint(3). isLinked(2,3). hasAngle(3,0,0). isLinked(1,3)."),
        ),
        ("k3", BASE.replace("isLinked(1,2).", "")),
        ("k4", BASE.replace("#const granularity = 180.", "")),
        ("k5", format!("{BASE} angle(90). hasAngle(1,90,0).")),
        ("k6", format!("{BASE} hasAngle(1,180,1).")),
    ];
    for (rule, text) in cases {
        let f = t.file(&format!("{rule}.lp"), text);
        let out = artic(&["check", &f, "--format", "json"]);
        assert_eq!(code(&out), 1, "{rule}: {}", stdout(&out));
        let rules = rules_in(&out);
        assert!(rules.iter().any(|r| r == rule), "{rule} not reported: {rules:?}");
    }
}

#[test]
fn plan_formats_and_exit_codes() {
    let t = TempDir::new("plan");
    // A missing KB: exit 2, the reason said once.
    let out = artic(&["plan", "/nonexistent.lp"]);
    assert_eq!(code(&out), 2);
    assert_eq!(stderr(&out).matches("No such file").count(), 1, "{}", stderr(&out));
    let out = artic(&["plan", &figure4()]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["mode"], "forward");
    assert_eq!(v["granularity"], 90);
    assert_eq!(v["length"], 4);
    assert_eq!(v["optimal"], true);
    assert_eq!(v["actions"].as_array().unwrap().len(), 4);
    assert_eq!(v["states"].as_array().unwrap().len(), 5);
    assert_eq!(v["states"][4], serde_json::json!([270, 270, 180, 270, 270]));
    for key in ["step", "link", "hold", "from", "to"] {
        assert!(v["actions"][0].get(key).is_some(), "{key}");
    }

    let both = artic(&["plan", &figure4(), "--mode", "both"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&both)).unwrap();
    assert_eq!(v["length"], 2);

    let asp = artic(&["plan", &figure4(), "--format", "asp"]);
    let text = stdout(&asp);
    assert_eq!(text.lines().count(), 4);
    assert!(
        text.lines().all(|l| l.starts_with("changeAngle(") && l.ends_with(").")),
        "{text}"
    );
    assert!(text.contains(",1).") && text.contains(",4)."));

    let pddl = artic(&["plan", &figure4(), "--format", "pddl"]);
    let text = stdout(&pddl);
    assert!(
        text.lines()
            .all(|l| l.starts_with("(increase_angle link") || l.starts_with("(decrease_angle link")),
        "{text}"
    );

    // A backward plan has no PDDL form: refused, not mangled.
    let out = artic(&["plan", &figure4(), "--mode", "both", "--format", "pddl"]);
    assert_eq!(code(&out), 2);
    assert!(stderr(&out).contains("forward moves only"));

    // -o writes the file and nothing to stdout.
    let target = t.0.join("plan.json");
    let out = artic(&["plan", &figure4(), "-o", &target.display().to_string()]);
    assert_eq!(code(&out), 0);
    assert!(stdout(&out).is_empty());
    assert!(std::fs::read_to_string(&target).unwrap().contains("\"length\": 4"));

    // The A* planner finds the same length.
    let out = artic(&["plan", &figure4(), "--mode", "both", "--planner", "astar"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["length"], 2);

    // No plan: exit 3 with the reason.
    let kb = t.file("last.lp", &BASE.replace("goal(2,0).", "goal(2,0). goal(1,0)."));
    let out = artic(&["plan", &kb, "--mode", "backward"]);
    assert_eq!(code(&out), 3);
    assert!(stderr(&out).contains("last link"), "{}", stderr(&out));
    assert!(
        stdout(&out).is_empty(),
        "never prints a plan that does not reach the goals"
    );

    // No plan, proven by the relaxation where the budget ran out (docs/geometry.md,
    // "When the budget runs out"): exit 3, not 4.
    let kb = repo().join("config/kb/7x20-off-grid-at-goal.lp").display().to_string();
    let object = repo().join("config/objects/7x20.toml").display().to_string();
    let out = artic(&["plan", &kb, "--mode", "both", "--object", &object, "--base", "0.7,0.3"]);
    assert_eq!(code(&out), 3, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("budget ran out") && stderr(&out).contains("never limit"),
        "{}",
        stderr(&out)
    );
    assert!(stdout(&out).is_empty());

    // Inconsistent KB: the check report, exit 1, no plan.
    let kb = t.file("bad.lp", &format!("{BASE} goal(2,180)."));
    let out = artic(&["plan", &kb]);
    assert_eq!(code(&out), 1);
    assert!(stderr(&out).contains("c6"), "{}", stderr(&out));
    assert!(stdout(&out).is_empty());

    assert_eq!(code(&artic(&["plan", "/nonexistent.lp"])), 2);
    assert_eq!(code(&artic(&["plan", &figure4(), "--mode", "sideways"])), 2);
}

#[test]
fn plan_stats_give_the_exit_code_and_the_planning_time() {
    let t = TempDir::new("stats");
    let stats = t.0.join("stats.json");
    let read = || -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap() };
    let object = repo().join("config/objects/5-link.toml").display().to_string();
    let last = t.file("last.lp", &BASE.replace("goal(2,0).", "goal(2,0). goal(1,0)."));
    let bad = t.file("bad.lp", &format!("{BASE} goal(2,180)."));
    let figure4 = figure4();
    // (args, exit code, planned?)
    let cases: [(Vec<&str>, u8, bool); 4] = [
        (vec![&figure4], 0, true),
        (vec![&figure4, "--object", &object, "--mode", "both"], 0, true),
        (vec![&last, "--mode", "backward"], 3, true),
        (vec![&bad], 1, false),
    ];
    for (args, exit, planned) in cases {
        let _ = std::fs::remove_file(&stats);
        let mut full = vec!["plan", "-o", "/dev/null", "--stats", stats.to_str().unwrap()];
        full.extend(args.iter().copied());
        let out = artic(&full);
        assert_eq!(code(&out), i32::from(exit), "{args:?}: {}", stderr(&out));
        let v = read();
        assert_eq!(v["exit"], exit, "{args:?}: {v}");
        match v["planning_ms"].as_f64() {
            Some(ms) => assert!(planned && ms.is_finite() && ms >= 0.0, "{args:?}: {v}"),
            None => assert!(!planned && v["planning_ms"].is_null(), "{args:?}: {v}"),
        }
    }
}

#[test]
fn validate_accepts_all_formats_and_locates_errors() {
    let t = TempDir::new("validate");
    for (mode, format) in [
        ("forward", "json"),
        ("forward", "asp"),
        ("forward", "pddl"),
        ("both", "json"),
        ("both", "asp"),
    ] {
        let plan = t.0.join(format!("{mode}.{format}"));
        let p = plan.display().to_string();
        assert_eq!(
            code(&artic(&[
                "plan",
                &figure4(),
                "--mode",
                mode,
                "--format",
                format,
                "-o",
                &p
            ])),
            0
        );
        let extra: &[&str] = if format == "asp" { &["--mode", mode] } else { &[] };
        let out = artic(&[&["validate", &figure4(), &p][..], extra].concat());
        assert_eq!(code(&out), 0, "{mode} {format}: {}", stdout(&out));
        assert!(stdout(&out).starts_with("valid"));
    }
    // The paper's Figure 6 plan, as printed there.
    let fig6 = t.file(
        "fig6.asp",
        "changeAngle(2,1,90,180,1) changeAngle(1,0,180,90,2)\nchangeAngle(3,2,90,180,3) changeAngle(1,0,270,180,4)\n",
    );
    assert_eq!(code(&artic(&["validate", &figure4(), &fig6])), 0);
    // A wrong second step is located.
    let bad = t.file("bad.asp", "changeAngle(2,1,90,180,1). changeAngle(1,0,0,270,2).");
    let out = artic(&["validate", &figure4(), &bad]);
    assert_eq!(code(&out), 1);
    assert!(stdout(&out).contains("step 2:"), "{}", stdout(&out));
    // A backward plan validated as forward is refused at its first backward step.
    let both = t.0.join("both.asp").display().to_string();
    let out = artic(&["validate", &figure4(), &both, "--mode", "forward"]);
    assert_eq!(code(&out), 1);
    assert!(
        stdout(&out).contains("step 1:") && stdout(&out).contains("not allowed in forward mode"),
        "{}",
        stdout(&out)
    );
    // A plan that stops short of the goals.
    let short = t.file("short.asp", "changeAngle(2,1,90,180,1).");
    let out = artic(&["validate", &figure4(), &short]);
    assert_eq!(code(&out), 1);
    assert!(stdout(&out).contains("goals do not hold"));
    // A tampered JSON state is caught.
    let json = std::fs::read_to_string(t.0.join("forward.json")).unwrap();
    let tampered = t.file(
        "tampered.json",
        &json.replacen("[270,270,180,270,270]", "[270,270,180,270,0]", 1),
    );
    assert_eq!(code(&artic(&["validate", &figure4(), &tampered])), 1);
    let garbage = t.file("garbage.json", "{\"not\": \"a plan\"}");
    assert_eq!(code(&artic(&["validate", &figure4(), &garbage])), 2);
}

#[test]
fn convert_round_trips() {
    let t = TempDir::new("convert");
    for (to, ext) in [("paper", "lp"), ("cap", "asp"), ("json", "json"), ("toml", "toml")] {
        let out = artic(&["convert", &figure4(), "--to", to]);
        assert_eq!(code(&out), 0);
        let f = t.file(&format!("fig4.{ext}"), &stdout(&out));
        let back = artic(&["plan", &f, "--mode", "both"]);
        assert_eq!(code(&back), 0, "{to}: {}", stderr(&back));
        let v: serde_json::Value = serde_json::from_str(&stdout(&back)).unwrap();
        assert_eq!(v["length"], 2, "{to}");
    }
    let bad = t.file("bad.json", "{\"joints\": [1], \"colour\": 3}");
    let out = artic(&["check", &bad]);
    assert_eq!(code(&out), 2);
    assert!(stderr(&out).contains("colour"), "{}", stderr(&out));
}

/// In a default build the clingo backend is refused with the way to get it.
#[cfg(not(feature = "clingo"))]
#[test]
fn clingo_backend_needs_the_feature() {
    for args in [
        &["plan", &figure4(), "--backend", "clingo"][..],
        &["check", &figure4(), "--backend", "clingo"][..],
    ] {
        let out = artic(args);
        assert_eq!(code(&out), 2);
        assert!(stderr(&out).contains("--features clingo"), "{}", stderr(&out));
    }
}

/// The same formats and exit codes with the clingo backend.
#[cfg(feature = "clingo")]
#[test]
fn clingo_backend_formats_and_exit_codes() {
    let t = TempDir::new("clingo");
    for strategy in ["incremental", "restart", "optsat", "choice"] {
        let out = artic(&["plan", &figure4(), "--backend", "clingo", "--strategy", strategy]);
        assert_eq!(code(&out), 0, "{strategy}: {}", stderr(&out));
        let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        if strategy == "choice" {
            assert_eq!(v["optimal"], false);
        } else {
            assert_eq!(v["length"], 4, "{strategy}");
            assert_eq!(v["optimal"], true, "{strategy}");
        }
        assert!(stderr(&out).contains("clingo ("), "progress line: {}", stderr(&out));
    }
    let out = artic(&[
        "plan",
        &figure4(),
        "--backend",
        "clingo",
        "--mode",
        "both",
        "--format",
        "asp",
    ]);
    assert_eq!(code(&out), 0);
    assert_eq!(stdout(&out).lines().count(), 2);
    let plan = t.file("both.asp", &stdout(&out));
    assert_eq!(code(&artic(&["validate", &figure4(), &plan, "--mode", "both"])), 0);
    let out = artic(&["plan", &figure4(), "--backend", "clingo", "--format", "pddl"]);
    assert_eq!(code(&out), 0);
    assert_eq!(stdout(&out).lines().count(), 4);

    // No plan (backward cannot turn link 2 of 2): exit 3 with the reason.
    let kb = t.file("last.lp", &BASE.replace("goal(2,0).", "goal(2,0). goal(1,0)."));
    let out = artic(&["plan", &kb, "--backend", "clingo", "--mode", "backward"]);
    assert_eq!(code(&out), 3, "{}", stderr(&out));
    assert!(stderr(&out).contains("no plan up to horizon"));
    // Time limit: exit 4 (a plan may exist), "no plan within".
    let hard = repo()
        .join("../shared/benchmarks/cap/asp/6_12/6_12_n1.asp")
        .display()
        .to_string();
    let out = artic(&["plan", &hard, "--backend", "clingo", "--timeout", "0.5"]);
    assert_eq!(code(&out), 4, "{}", stderr(&out));
    assert!(stderr(&out).contains("no plan within"), "{}", stderr(&out));
    assert_eq!(
        code(&artic(&["plan", &figure4(), "--backend", "clingo", "--timeout", "-1"])),
        2
    );
    // An unreadable encoding is an error naming it.
    let out = artic(&[
        "plan",
        &figure4(),
        "--backend",
        "clingo",
        "--encoding",
        "/nonexistent.lp",
    ]);
    assert_eq!(code(&out), 2);
    assert!(stderr(&out).contains("/nonexistent.lp"));
    // An edited encoding whose plans are wrong is caught by the validator, not printed:
    // here r6/r7 let a link jump by any angle.
    let fixed = std::fs::read_to_string(repo().join("config/encodings/forward.lp")).unwrap();
    let jumpy = fixed.replace(":- changeAngle(J1,J2,A,Ai,t), not ok(J1,J2,A,Ai,t).", "");
    assert_ne!(jumpy, fixed);
    let enc = t.file("jumpy.lp", &jumpy);
    let out = artic(&["plan", &figure4(), "--backend", "clingo", "--encoding", &enc]);
    assert_eq!(code(&out), 1, "{}", stderr(&out));
    assert!(stderr(&out).contains("invalid plan"), "{}", stderr(&out));
    assert!(stdout(&out).is_empty());

    // check --backend clingo: same exit codes, paper rule ids from ASP.
    assert_eq!(code(&artic(&["check", &figure4(), "--backend", "clingo"])), 0);
    let bad = t.file("bad.lp", &format!("{BASE} isLinked(2,2). goal(2,180)."));
    let out = artic(&["check", &bad, "--backend", "clingo", "--format", "json"]);
    assert_eq!(code(&out), 1);
    let rules = rules_in(&out);
    assert!(
        rules.contains(&"c2".to_string()) && rules.contains(&"c6".to_string()),
        "{rules:?}"
    );
}

/// `artic check --object`: the initial and goal configurations are checked
/// geometrically (g1–g4), naming the links.
#[test]
fn check_with_an_object_reports_geometric_rules() {
    let t = TempDir::new("geometry");
    let object = repo().join("config/objects/5-link.toml").display().to_string();
    let ok = artic(&["check", &figure4(), "--object", &object]);
    assert_eq!(code(&ok), 0, "{}{}", stdout(&ok), stderr(&ok));
    // Moved to the far corner, the initial configuration hangs off the table.
    let out = artic(&[
        "check",
        &figure4(),
        "--object",
        &object,
        "--base",
        "0.9,0.7",
        "--format",
        "json",
    ]);
    assert_eq!(code(&out), 1);
    assert!(rules_in(&out).iter().all(|r| r == "g2"), "{}", stdout(&out));
    assert!(stdout(&out).contains("initial:link(1)"));
    // A square spiral start puts link 5 onto link 1, and the ends of links 4 and 5 on
    // the joints of links 1 and 2 (thick links collide at a shared joint point too).
    let kb = t.file(
        "spiral.lp",
        &std::fs::read_to_string(figure4()).unwrap().replace(
            "hasAngle(1,90,0). hasAngle(2,180,0). hasAngle(3,180,0).\nhasAngle(4,270,0). hasAngle(5,270,0).",
            "hasAngle(1,0,0). hasAngle(2,90,0). hasAngle(3,180,0).\nhasAngle(4,270,0). hasAngle(5,0,0).",
        ),
    );
    let out = artic(&["check", &kb, "--object", &object, "--format", "json"]);
    assert_eq!(code(&out), 1, "{}", stdout(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let g1: Vec<&serde_json::Value> = v["violations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|x| x["rule"] == "g1")
        .map(|x| &x["atoms"])
        .collect();
    let pair = |a: u8, b: u8| serde_json::json!([format!("initial:link({a})"), format!("initial:link({b})")]);
    assert_eq!(g1, [&pair(1, 4), &pair(1, 5), &pair(2, 5)]);
    // Wrong object for the KB, bad model files: exit 2 naming the problem.
    let three = repo().join("config/objects/3x40.toml").display().to_string();
    let out = artic(&["check", &figure4(), "--object", &three]);
    assert_eq!(code(&out), 2);
    assert!(stderr(&out).contains("3 links but the KB has 5"));
    let bad = t.file(
        "bad.toml",
        "name = \"x\"\nlengths = [0.2, -0.2, 0.2, 0.2, 0.2]\nthickness = 0.03\n",
    );
    let out = artic(&["check", &figure4(), "--object", &bad]);
    assert_eq!(code(&out), 2);
    assert!(stderr(&out).contains("lengths[1]"), "{}", stderr(&out));
    let typo = t.file("typo.toml", "name = \"x\"\nlengths = [0.2]\nthicknes = 0.03\n");
    let out = artic(&["check", &figure4(), "--object", &typo]);
    assert_eq!(code(&out), 2);
    assert!(stderr(&out).contains("thicknes"), "{}", stderr(&out));
}

/// `artic plan --object`: a shortest executable plan with arms, grasps, pivots and
/// base points, re-checked by `artic validate --object`; tampering is caught.
#[test]
fn plan_with_geometry_and_validate_it_independently() {
    let t = TempDir::new("geoplan");
    let object = repo().join("config/objects/5-link.toml").display().to_string();
    let kb = repo().join("config/kb/self-collision.lp").display().to_string();
    let angle_only = artic(&["plan", &kb]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&angle_only)).unwrap();
    let optimum = v["length"].as_u64().unwrap();
    let out = artic(&["plan", &kb, "--object", &object]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert!(
        v["length"].as_u64().unwrap() > optimum,
        "the angle-only optimum collides here"
    );
    let a = &v["actions"][1];
    for key in ["arm_hold", "arm_turn", "grasp_hold", "grasp_turn", "pivot"] {
        assert!(a.get(key).is_some(), "{key} missing: {a}");
    }
    assert_eq!(
        v["bases"].as_array().unwrap().len(),
        v["states"].as_array().unwrap().len()
    );
    assert!(v["motions"].as_u64().unwrap() <= v["length"].as_u64().unwrap());
    let plan = t.file("plan.json", &stdout(&out));
    let ok = artic(&["validate", &kb, &plan, "--object", &object]);
    assert_eq!(code(&ok), 0, "{}", stdout(&ok));
    // The angle-only plan is valid as angles but not physically.
    let flat = t.file("flat.json", &stdout(&angle_only));
    assert_eq!(code(&artic(&["validate", &kb, &flat])), 0);
    let out = artic(&["validate", &kb, &flat, "--object", &object]);
    assert_eq!(code(&out), 1, "{}", stdout(&out));
    assert!(stdout(&out).contains("step "), "{}", stdout(&out));
    // A moved grasp point is caught.
    let text = std::fs::read_to_string(&plan).unwrap();
    let grasp = v["actions"][0]["grasp_turn"].to_string();
    let tampered = t.file("tampered.json", &text.replacen(&grasp, "[9.0,9.0]", 1));
    assert_eq!(code(&artic(&["validate", &kb, &tampered, "--object", &object])), 1);
    // --no-geometry gives the paper's model back.
    let out = artic(&["plan", &kb, "--object", &object, "--no-geometry"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["length"].as_u64().unwrap(), optimum);
    // A start off the table: refused with the rule, exit 1.
    let out = artic(&["plan", &figure4(), "--object", &object, "--base", "1.0,0.7"]);
    assert_eq!(code(&out), 1);
    assert!(stderr(&out).contains("g2"), "{}", stderr(&out));
}

#[test]
fn plan_draws_a_storyboard() {
    let t = TempDir::new("svg");
    let svg = t.0.join("story.svg");
    let object = repo().join("config/objects/5-link.toml").display().to_string();
    let out = artic(&[
        "plan",
        &figure4(),
        "--object",
        &object,
        "--svg",
        &svg.display().to_string(),
    ]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    assert_eq!(
        text.matches("<g>").count(),
        v["states"].as_array().unwrap().len(),
        "one panel per state"
    );
    assert_eq!(
        text.matches("data-link=").count(),
        5 * v["states"].as_array().unwrap().len()
    );
}

/// A goal that folds the object onto itself is refused up front with the reason.
#[test]
fn an_impossible_goal_is_refused_with_the_reason() {
    let t = TempDir::new("badgoal");
    let object = repo().join("config/objects/5-link.toml").display().to_string();
    let kb = t.file(
        "fold.lp",
        &std::fs::read_to_string(figure4()).unwrap().replace(
            "goal(1,270). goal(2,270). goal(3,180). goal(4,270).\ngoal(5,270).",
            "goal(1,0). goal(2,180). goal(3,0). goal(4,0).\ngoal(5,0).",
        ),
    );
    let out = artic(&["plan", &kb, "--object", &object]);
    assert_eq!(code(&out), 3, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("goal configuration itself") && stderr(&out).contains("g4"),
        "{}",
        stderr(&out)
    );
    let ok = artic(&["plan", &figure4(), "--object", &object]);
    assert!(stderr(&ok).contains("arm motion(s)"), "{}", stderr(&ok));
}

#[test]
fn a_search_stopped_by_its_budget_is_not_called_no_plan() {
    let object = repo().join("config/objects/5-link.toml").display().to_string();
    // Figure 4 forward needs 14 executable actions: 3 expanded states are not enough.
    let out = artic(&["plan", &figure4(), "--object", &object, "--max-states", "3"]);
    assert_eq!(code(&out), 4, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("budget") && stderr(&out).contains("may still exist"),
        "{}",
        stderr(&out)
    );
    assert!(!stderr(&out).contains("no executable plan in"), "{}", stderr(&out));
    let out = artic(&["plan", &figure4(), "--object", &object, "--timeout", "0"]);
    assert_eq!(code(&out), 2, "{}", stderr(&out));
    // A start and a goal both off the table (base beyond the far edge): exit 1, both listed.
    let out = artic(&["plan", &figure4(), "--object", &object, "--base", "1.5,0.0"]);
    assert_eq!(code(&out), 1);
    let err = stderr(&out);
    assert!(err.contains("start: g2") && err.contains("goal: g2"), "{err}");
}

#[test]
fn status_without_a_supervisor_exits_3_and_says_why() {
    let prefix = format!("artic_cli_status{}_", std::process::id());
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_artic"))
        .args(["status", "--wait", "0.3"])
        .env("ARTIC_IPC_PREFIX", &prefix)
        .output()
        .unwrap();
    artic_runtime::bus::remove_domain_files(&prefix);
    assert_eq!(out.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is articd running"));
}
