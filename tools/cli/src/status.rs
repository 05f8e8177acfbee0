//! `artic status` and `artic logs`: what operators look at.
//!
//! `artic status` reads the supervisor's last published status
//! (`artic/v1/supervisor_status`, history 1) and prints it; `--watch` follows it.
//! `artic logs` pretty-prints articd's JSON log (`--log-format json`) from a file
//! or stdin, with `--follow`, `--level` and `--episode` filters.

use std::io::{BufRead, Seek};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use artic_protocol::check;
use artic_protocol::check::RejectKind;
use artic_protocol::protocol::{monotonic_ns, qos, read_reason, service, SupervisorStatus};
use artic_runtime::bus::Bus;
use artic_solver::model::Deg;

use crate::exit;
use artic_protocol::supervisor::{state_name, FaultKind};

#[derive(clap::Args, Debug)]
pub struct StatusArgs {
    /// Keep printing every status change until Ctrl-C.
    #[arg(long)]
    pub watch: bool,
    /// One JSON object per status.
    #[arg(long)]
    pub json: bool,
    /// How long to wait for a supervisor, seconds.
    #[arg(long, default_value_t = 2.0)]
    pub wait: f64,
}

fn describe(s: &SupervisorStatus, json: bool) -> String {
    let state = state_name(s.state).unwrap_or("unknown");
    let cfg: Vec<Deg> = s.config_mdeg[..usize::from(s.links)]
        .iter()
        .map(|&m| Deg::from_milli(i64::from(m)))
        .collect();
    let cause = read_reason(&s.last_replan_cause, s.cause_len);
    let age_ms = monotonic_ns().saturating_sub(s.time_ns) as f64 / 1e6;
    let fault = FaultKind::from_code(s.fault).map(FaultKind::describe);
    // Frames dropped, by reason (the names of docs/ipc.md's validation table).
    let by_reason: Vec<(&str, u64)> = RejectKind::ALL
        .iter()
        .map(|k| (k.name(), s.frames_dropped_by[k.code()]))
        .filter(|(_, n)| *n > 0)
        .collect();
    if json {
        return serde_json::json!({
            "state": state, "fault": fault, "episode": s.episode, "plan": s.plan_id, "plan_ready": s.plan_ready == 1,
            "step": s.step, "steps": s.steps,
            "configuration": cfg, "replans": s.replans, "last_replan_cause": cause,
            "plans": s.plans, "actions_confirmed": s.actions_confirmed, "plan_failures": s.plan_failures,
            "plans_rejected": s.plans_rejected, "commands_blocked": s.commands_blocked,
            "commands_stopped": s.commands_stopped, "arm_failures": s.arm_failures,
            "frames_accepted": s.frames_accepted, "frames_dropped": s.frames_dropped,
            "frames_unusable": s.frames_unusable, "frames_superseded": s.frames_superseded,
            "frames_dropped_by": by_reason.iter().map(|(k, n)| (k.to_string(), serde_json::json!(n))).collect::<serde_json::Map<_, _>>(),
            "feedback_dropped": s.feedback_dropped, "age_ms": age_ms,
        })
        .to_string();
    }
    let mut out = format!("state:         {state} (episode {})\n", s.episode);
    if let Some(f) = fault {
        out += &format!("fault:         {f}\n");
    }
    if s.steps > 0 {
        out += &format!(
            "plan:          {} — {} of {} actions done\n",
            s.plan_id, s.step, s.steps
        );
    }
    if s.plan_ready == 1 {
        out += "next plan:     ready, adopted when the interrupted motion ends\n";
    }
    out += &format!("configuration: {cfg:?}\n");
    out += &format!(
        "replans:       {}{}\n",
        s.replans,
        if cause.is_empty() {
            String::new()
        } else {
            format!(" — last: {cause}")
        }
    );
    out += &format!(
        "plans:         {} adopted, {} requests failed, {} rejected by re-validation\n",
        s.plans, s.plan_failures, s.plans_rejected
    );
    out += &format!(
        "actions:       {} confirmed, {} arm failures, {} commands blocked, {} running commands stopped\n",
        s.actions_confirmed, s.arm_failures, s.commands_blocked, s.commands_stopped
    );
    out += &format!(
        "frames:        {} read as a configuration, {} without one, {} from before the last motion's end, {} dropped{}\n",
        s.frames_accepted,
        s.frames_unusable,
        s.frames_superseded,
        s.frames_dropped,
        if by_reason.is_empty() {
            String::new()
        } else {
            format!(
                " ({})",
                by_reason.iter().map(|(k, n)| format!("{k} {n}")).collect::<Vec<_>>().join(", ")
            )
        }
    );
    if s.feedback_dropped > 0 {
        out += &format!("arm feedback:  {} dropped\n", s.feedback_dropped);
    }
    out += &format!("updated:       {age_ms:.0} ms ago");
    out
}

/// Exit 0 with a status, 3 when no supervisor answered within `--wait`.
pub fn status(args: &StatusArgs) -> Result<u8> {
    artic_runtime::shutdown::install();
    let bus = Bus::new(&format!("artic-status-{}", std::process::id())).context("starting an iceoryx2 node")?;
    let rx = bus.receiver::<SupervisorStatus>(service::SUPERVISOR_STATUS, qos::SUPERVISOR_STATUS)?;
    let until = Instant::now() + Duration::from_secs_f64(args.wait.max(0.0));
    let mut last: Option<SupervisorStatus> = None;
    loop {
        rx.wait(Duration::from_millis(100))?;
        while let Some(s) = rx.receive()? {
            if check::supervisor_status(&s).is_ok() {
                let changed = last.is_none_or(|l| {
                    (l.state, l.step, l.replans, l.config_mdeg) != (s.state, s.step, s.replans, s.config_mdeg)
                });
                if args.watch && changed {
                    println!("{}\n", describe(&s, args.json));
                }
                last = Some(*s);
            }
        }
        if artic_runtime::shutdown::requested() {
            return Ok(exit::OK);
        }
        match (&last, args.watch) {
            (Some(s), false) => {
                println!("{}", describe(s, args.json));
                return Ok(exit::OK);
            }
            (None, _) if Instant::now() >= until => {
                eprintln!("artic: no supervisor status on {} within {:.1} s (is articd running, with the same ARTIC_IPC_PREFIX?)", service::SUPERVISOR_STATUS, args.wait);
                return Ok(exit::NO_PLAN);
            }
            _ => {}
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct LogsArgs {
    /// articd's JSON log file; `-` or nothing reads stdin (`journalctl -u articd -o cat | artic logs`).
    pub file: Option<PathBuf>,
    /// Keep reading as the file grows.
    #[arg(long, short)]
    pub follow: bool,
    /// Lowest level shown: error, warn, info, debug, trace.
    #[arg(long, default_value = "info")]
    pub level: String,
    /// Only lines of this episode.
    #[arg(long)]
    pub episode: Option<u64>,
}

fn rank(level: &str) -> u8 {
    match level.to_ascii_lowercase().as_str() {
        "error" => 0,
        "warn" => 1,
        "info" => 2,
        "debug" => 3,
        _ => 4,
    }
}

/// One pretty line, or None when filtered out (or not a JSON log line).
pub fn pretty(line: &str, min: u8, episode: Option<u64>) -> Option<String> {
    let v: serde_json::Value = serde_json::from_str(line).ok()?;
    let level = v.get("level").and_then(|l| l.as_str()).unwrap_or("INFO");
    if rank(level) > min {
        return None;
    }
    let span = v.get("span");
    let ep = span.and_then(|s| s.get("episode")).and_then(|e| e.as_u64());
    if episode.is_some() && ep != episode {
        return None;
    }
    let time = v.get("timestamp").and_then(|t| t.as_str()).unwrap_or("");
    let time = time.get(11..23).unwrap_or(time);
    let msg = v.get("message").and_then(|m| m.as_str()).unwrap_or("");
    let mut out = format!("{time} {level:<5} ");
    if let Some(s) = span {
        let get = |k: &str| s.get(k).map(|x| x.to_string()).unwrap_or_default();
        out += &format!("[ep {} plan {} step {}] ", get("episode"), get("plan"), get("step"));
    }
    if msg == "transition" {
        let f = |k: &str| v.get(k).and_then(|x| x.as_str()).unwrap_or("");
        out += &format!("{} → {}: {}", f("from"), f("to"), f("cause"));
    } else {
        out += msg;
        if let Some(obj) = v.as_object() {
            for (k, x) in obj {
                if !matches!(
                    k.as_str(),
                    "timestamp" | "level" | "message" | "span" | "spans" | "target"
                ) {
                    out += &format!(" {k}={}", x.as_str().map_or_else(|| x.to_string(), str::to_owned));
                }
            }
        }
    }
    Some(out)
}

pub fn logs(args: &LogsArgs) -> Result<u8> {
    let min = rank(&args.level);
    let print = |line: &str| {
        if let Some(p) = pretty(line, min, args.episode) {
            println!("{p}");
        }
    };
    match args.file.as_deref().filter(|p| p.as_os_str() != "-") {
        None => {
            for line in std::io::stdin().lock().lines() {
                print(&line?);
            }
        }
        Some(path) => {
            let mut f = std::fs::File::open(path).with_context(|| path.display().to_string())?;
            let mut pos = 0u64;
            artic_runtime::shutdown::install();
            loop {
                f.seek(std::io::SeekFrom::Start(pos))?;
                let mut r = std::io::BufReader::new(&f);
                let mut line = String::new();
                while r.read_line(&mut line)? > 0 {
                    if !line.ends_with('\n') {
                        break; // a partial line: read it again once complete
                    }
                    pos += line.len() as u64;
                    print(line.trim_end());
                    line.clear();
                }
                if !args.follow || artic_runtime::shutdown::requested() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(200));
            }
        }
    }
    Ok(exit::OK)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transitions_are_pretty_and_filters_apply() {
        let l = r#"{"timestamp":"2026-12-12T08:55:55.385487Z","level":"INFO","message":"transition","from":"Planning","to":"Executing","cause":"plan 2","span":{"episode":1,"plan":2,"step":0,"name":"supervisor"}}"#;
        let p = pretty(l, 2, None).unwrap();
        assert!(
            p.contains("08:55:55.385")
                && p.contains("[ep 1 plan 2 step 0]")
                && p.contains("Planning → Executing: plan 2"),
            "{p}"
        );
        assert_eq!(pretty(l, 2, Some(2)), None);
        assert_eq!(pretty(l, 1, None), None);
        let w = r#"{"timestamp":"t","level":"WARN","message":"frame dropped","reason":"stale"}"#;
        assert!(pretty(w, 1, None).unwrap().contains("frame dropped reason=stale"));
        assert_eq!(pretty("not json", 4, None), None);
    }
}
