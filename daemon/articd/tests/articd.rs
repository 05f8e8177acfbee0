//! `articd`'s own start-up checks: settings refused before anything starts.

use artic_tests::cli::{repo, TempDir};

#[test]
fn articd_check_config_names_the_bad_key() {
    let t = TempDir::new("articd-config");
    let settings = |edits: &[(&str, &str, toml::Value)]| {
        artic_runtime::settings::rewrite(&repo().join("config/artic.toml"), edits).unwrap()
    };
    let ok = t.file("ok.toml", &settings(&[]));
    let run = |f: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_articd"))
            .args(["--config", f, "--check-config"])
            .output()
            .unwrap()
    };
    let out = run(&ok);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("5 links"));
    let bad = t.file(
        "bad.toml",
        &settings(&[("planning", "workers", toml::Value::Integer(0))]),
    );
    let out = run(&bad);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("planning.workers"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Without --config: $ARTIC_CONFIG, else (no /etc/artic/artic.toml here) the checkout's.
    let via_env = std::process::Command::new(env!("CARGO_BIN_EXE_articd"))
        .arg("--check-config")
        .env("ARTIC_CONFIG", &bad)
        .output()
        .unwrap();
    assert_eq!(via_env.status.code(), Some(2), "the file named by ARTIC_CONFIG is used");
    let plain = std::process::Command::new(env!("CARGO_BIN_EXE_articd"))
        .arg("--check-config")
        .env_remove("ARTIC_CONFIG")
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&plain.stdout) + String::from_utf8_lossy(&plain.stderr);
    if std::path::Path::new(artic_runtime::settings::SYSTEM_PATH).exists() {
        assert!(said.contains(artic_runtime::settings::SYSTEM_PATH), "{said}");
    } else {
        assert_eq!(plain.status.code(), Some(0), "{said}");
        assert!(said.contains("config/artic.toml"), "{said}");
    }
    // A KB whose start is no valid placement of the object (partial-goals.lp on the
    // 5-link object: links 1 and 4 overlap) is refused, not "ok".
    let kb = repo().join("config/kb/partial-goals.lp").display().to_string();
    let bad = t.file("badkb.toml", &settings(&[("object", "kb", toml::Value::String(kb))]));
    let out = run(&bad);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("object.kb") && err.contains("g1"), "{err}");
}

/// Hostile settings: each is refused with the key named, exit 2, and nothing is
/// started (no iceoryx2 resource appears in the test's domain).
#[test]
fn articd_refuses_hostile_settings_before_starting_anything() {
    let t = TempDir::new("hostile");
    let config = repo().join("config");
    let fig4 = std::fs::read_to_string(config.join("kb/figure4.lp")).unwrap();
    let five = std::fs::read_to_string(config.join("objects/5-link.toml")).unwrap();
    let base = |object: &str, kb: &str| {
        format!(
            "[object]\nmodel = \"{object}\"\ncell = \"{}\"\nkb = \"{kb}\"\n",
            config.join("cells/baxter.toml").display()
        )
    };
    let object = |name: &str, text: &str| t.file(name, text);
    let kb = |name: &str, text: &str| t.file(name, text);
    let good_obj = object("good.toml", &five);
    let good_kb = kb("good.lp", &fig4);
    let long: String = format!(
        "name = \"long\"\nthickness = 0.03\nlengths = [{}]\n",
        vec!["0.1"; 10_000].join(", ")
    );
    let cases: Vec<(String, &str)> = vec![
        // Wrong type, unknown key, missing section.
        (base(&good_obj, &good_kb) + "[camera]\nrate_hz = \"fast\"\n", "rate_hz"),
        (base(&good_obj, &good_kb) + "[camera]\nframerate = 30\n", "framerate"),
        ("[planning]\nworkers = 2\n".to_string(), "object"),
        // Granularity 7 (does not divide 360): the KB is inconsistent (k4).
        (
            base(
                &good_obj,
                &kb("g7.lp", &fig4.replace("granularity = 90", "granularity = 7")),
            ),
            "object.kb",
        ),
        // Negative lengths, no links, 10 000 links.
        (
            base(
                &object("neg.toml", &five.replace("0.20, 0.20, 0.20", "0.20, -0.20, 0.20")),
                &good_kb,
            ),
            "lengths[1]",
        ),
        (
            base(
                &object("none.toml", "name = \"none\"\nthickness = 0.03\nlengths = []\n"),
                &good_kb,
            ),
            "lengths",
        ),
        (base(&object("long.toml", &long), &good_kb), "object.model"),
        // Impossible values.
        (
            base(&good_obj, &good_kb) + "[supervisor]\ncommand_timeout_ms = 0\n",
            "supervisor.command_timeout_ms",
        ),
        (
            base(&good_obj, &good_kb) + "[perception]\nangle_deg = -1\n",
            "angle_deg",
        ),
    ];
    let prefix = format!("artic_cli_hostile{}_", std::process::id());
    for (i, (text, key)) in cases.iter().enumerate() {
        let f = t.file(&format!("s{i}.toml"), text);
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_articd"))
            .args(["--config", &f])
            .env("ARTIC_IPC_PREFIX", &prefix)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "case {i}: {err}");
        assert!(err.contains(key), "case {i}: expected {key:?} in: {err}");
    }
    let started = artic_runtime::bus::domain_files(&prefix);
    assert!(started.is_empty(), "articd started something: {started:?}");
}
