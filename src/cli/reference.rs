//! What the program says about itself, generated from its clap definitions so that it
//! cannot drift: the command reference `docs/cli.md` (`exolink reference`; a test
//! fails when the file is stale), man pages and shell completions (`exolink manpages DIR`,
//! `exolink completions SHELL`, which `scripts/install` puts in place).

use super::{Path, Result, command};
use std::fmt::Write;

/// The command reference, one section per command and subcommand, every option with
/// its value, meaning, default (marked as the default) and allowed values.
pub(crate) fn markdown() -> String {
    let mut out = String::from(
        "# exolink command reference\n\n\
         Generated from the program's own option definitions: `cargo test` fails when this \
         file is out of date, and `UPDATE_DOCS=1 cargo test --bin exolink reference` rewrites \
         it. `exolink COMMAND --help` prints the same, and `man exolink-COMMAND` too once \
         `scripts/install` has run.\n",
    );
    let mut cmd = command();
    cmd.build();
    section(&mut out, &cmd, "exolink", 2);
    out
}

/// The visible subcommands of `cmd` (not `help`).
fn subcommands(cmd: &clap::Command) -> impl Iterator<Item = &clap::Command> {
    cmd.get_subcommands()
        .filter(|s| !s.is_hide_set() && s.get_name() != "help")
}

fn section(out: &mut String, cmd: &clap::Command, path: &str, level: usize) {
    let _ = write!(out, "\n{} `{path}`\n\n", "#".repeat(level));
    if let Some(about) = cmd.get_long_about().or(cmd.get_about()) {
        let _ = writeln!(out, "{}\n", about.to_string().trim());
    }
    let usage = cmd.clone().bin_name(path).render_usage().to_string();
    let _ = writeln!(out, "```text\n{}\n```", usage.trim());
    let args: Vec<&clap::Arg> = cmd
        .get_arguments()
        .filter(|a| !a.is_hide_set() && !matches!(a.get_id().as_str(), "help" | "version"))
        .collect();
    if !args.is_empty() {
        out.push('\n');
    }
    for a in args {
        let _ = writeln!(out, "- {}", argument(a));
    }
    for sub in subcommands(cmd) {
        section(out, sub, &format!("{path} {}", sub.get_name()), (level + 1).min(4));
    }
}

/// One option as a list item: `--name <VALUE>`, its help, its default, its values.
fn argument(a: &clap::Arg) -> String {
    let value = a
        .get_value_names()
        .map(|v| v.iter().map(|n| format!("<{n}>")).collect::<Vec<_>>().join(" "));
    let takes_value = a.get_num_args().is_some_and(|n| n.takes_values());
    let mut name = match (a.get_long(), a.get_short()) {
        (Some(l), Some(s)) => format!("`-{s}`, `--{l}"),
        (Some(l), None) => format!("`--{l}"),
        (None, Some(s)) => format!("`-{s}"),
        (None, None) => format!(
            "`{}",
            value.clone().unwrap_or_else(|| a.get_id().to_string().to_uppercase())
        ),
    };
    let named = a.get_long().is_some() || a.get_short().is_some();
    if let Some(v) = value.filter(|_| takes_value && named) {
        name += &format!(" {v}");
    }
    name.push('`');
    let help = a
        .get_long_help()
        .or(a.get_help())
        .map(|h| h.to_string().split_whitespace().collect::<Vec<_>>().join(" "))
        .unwrap_or_default();
    let mut item = format!("{name} — {help}");
    let defaults: Vec<String> = a
        .get_default_values()
        .iter()
        .map(|d| d.to_string_lossy().into_owned())
        .collect();
    if !defaults.is_empty() && takes_value {
        let _ = write!(item, " *Default: `{}`.*", defaults.join(" "));
    }
    let values: Vec<String> = a
        .get_possible_values()
        .iter()
        .filter(|v| !v.is_hide_set())
        .map(|v| format!("`{}`", v.get_name()))
        .collect();
    if !values.is_empty() && takes_value {
        let _ = write!(item, " Values: {}.", values.join(", "));
    }
    if a.is_required_set() {
        item += " Required.";
    }
    item
}

/// Writes `exolink.1` and one `exolink-COMMAND.1` per command (and subcommand) into
/// `dir`, each through a temporary file and a rename; the files written.
pub(crate) fn manpages(dir: &Path) -> Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    let mut cmd = command();
    cmd.build();
    let mut written = Vec::new();
    page(dir, &cmd, "exolink", &mut written)?;
    Ok(written)
}

fn page(dir: &Path, cmd: &clap::Command, name: &str, written: &mut Vec<std::path::PathBuf>) -> Result<()> {
    let named = cmd
        .clone()
        .name(name.to_string())
        .bin_name(name.replace('-', " "))
        .version(env!("CARGO_PKG_VERSION"));
    let mut bytes = Vec::new();
    clap_mangen::Man::new(named).render(&mut bytes)?;
    let path = dir.join(format!("{name}.1"));
    exolink::files::write_atomic(&path, &bytes)?;
    written.push(path);
    for sub in subcommands(cmd) {
        page(dir, sub, &format!("{name}-{}", sub.get_name()), written)?;
    }
    Ok(())
}

/// The completion script for `shell`.
pub(crate) fn completions(shell: clap_complete::Shell) -> String {
    let mut bytes = Vec::new();
    clap_complete::generate(shell, &mut command(), "exolink", &mut bytes);
    String::from_utf8_lossy(&bytes).into_owned()
}

#[cfg(test)]
/// The `exolink …` command lines of a Markdown text's ```sh blocks, as words (a `#`
/// comment dropped); lines with shell substitutions (`$(…)`, `{}`) are a template, not a
/// command, and are left out.
fn shell_command_lines(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut in_sh = false;
    for l in text.lines() {
        if l.starts_with("```") {
            in_sh = l == "```sh";
            continue;
        }
        let line = l.split(" #").next().unwrap_or("").trim();
        if !in_sh || !line.starts_with("exolink ") || line.contains('$') || line.contains('{') {
            continue;
        }
        out.push(line.split_whitespace().map(str::to_string).collect());
    }
    out
}

#[cfg(test)]
/// What is wrong with a guide's command synopses (its ```text blocks of `exolink …`
/// lines) against the program: an option a command does not have, a bracketed value
/// that is neither the option's default nor a placeholder (`N`, `MM`, `a|b`), a command
/// the program has that no synopsis shows.
pub(crate) fn readme_synopsis_problems(readme: &str) -> Vec<String> {
    let mut root = command();
    root.build();
    let mut problems = Vec::new();
    let mut shown: Vec<String> = Vec::new();
    for line in synopsis_lines(readme) {
        let words: Vec<&str> = line.split_whitespace().collect();
        let mut cmd = &root;
        let mut path = vec!["exolink".to_string()];
        for w in &words[1..] {
            match cmd.find_subcommand(w.trim_start_matches('[')) {
                Some(sub) if !w.starts_with('-') => {
                    path.push(sub.get_name().to_string());
                    cmd = sub;
                }
                _ => break,
            }
        }
        shown.push(path.join(" "));
        problems.extend(option_problems(cmd, &path.join(" "), &words));
    }
    for p in all_paths(&root, "exolink") {
        if !shown.iter().any(|s| s == &p) {
            problems.push(format!("`{p}` is in no synopsis"));
        }
    }
    problems
}

#[cfg(test)]
/// The `exolink …` lines of the README's text blocks, each with its continuation lines.
fn synopsis_lines(readme: &str) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut in_text = false;
    for l in readme.lines() {
        if l.starts_with("```") {
            in_text = l == "```text";
            continue;
        }
        if !in_text {
            continue;
        }
        if l.starts_with("exolink") {
            lines.push(l.to_string());
        } else if let Some(last) = lines.last_mut().filter(|_| l.starts_with(' ')) {
            last.push(' ');
            last.push_str(l.trim());
        }
    }
    lines
}

#[cfg(test)]
fn option_problems(cmd: &clap::Command, path: &str, words: &[&str]) -> Vec<String> {
    let mut problems = Vec::new();
    for (i, w) in words.iter().enumerate() {
        let Some(flag) = w.trim_start_matches('[').strip_prefix("--") else {
            continue;
        };
        let flag = flag.trim_end_matches(']');
        let Some(arg) = cmd.get_arguments().find(|a| a.get_long() == Some(flag)) else {
            problems.push(format!("`{path}` has no --{flag}"));
            continue;
        };
        let bracketed = w.starts_with('[');
        let Some(value) = words
            .get(i + 1)
            .filter(|v| bracketed && !v.starts_with('-') && !v.starts_with('['))
        else {
            continue;
        };
        let value = value.trim_end_matches(']');
        // `N`, `MM`, `WxH`, `a|b`, `ID,…`: a placeholder; a number is read as the default.
        let placeholder = value.contains('|') || value.contains('…') || value.chars().any(|c| c.is_ascii_uppercase());
        let defaults: Vec<String> = arg
            .get_default_values()
            .iter()
            .map(|d| d.to_string_lossy().into_owned())
            .collect();
        let numeric = value.chars().next().is_some_and(|c| c.is_ascii_digit());
        // A default the program sets itself (an option left unset means "the study's" or
        // "the screen's") is stated in the option's help.
        let help = arg
            .get_long_help()
            .or(arg.get_help())
            .map(|h| h.to_string())
            .unwrap_or_default();
        let stated = help.contains("default")
            && help
                .split(|c: char| c.is_whitespace() || "();:[]`".contains(c))
                .any(|t| t == value);
        if numeric && !defaults.iter().any(|d| d == value) && !placeholder && !stated {
            problems.push(format!(
                "`{path}`: [--{flag} {value}] reads as the default, which is {}",
                if defaults.is_empty() {
                    "none".to_string()
                } else {
                    defaults.join(" ")
                }
            ));
        }
    }
    problems
}

#[cfg(test)]
/// Every visible command path, `exolink` itself aside.
fn all_paths(cmd: &clap::Command, path: &str) -> Vec<String> {
    let mut out = Vec::new();
    for sub in subcommands(cmd) {
        let p = format!("{path} {}", sub.get_name());
        // A bare group of subcommands (`gait`) is shown by its subcommands.
        let own = sub
            .get_arguments()
            .any(|a| !matches!(a.get_id().as_str(), "help" | "version"));
        if own || !sub.has_subcommands() {
            out.push(p.clone());
        }
        out.extend(all_paths(sub, &p));
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    fn read(path: &str) -> String {
        std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap()
    }

    #[test]
    fn the_guides_synopses_are_the_programs() {
        let problems = super::readme_synopsis_problems(&read("docs/guide.md"));
        assert!(problems.is_empty(), "docs/guide.md:\n{}", problems.join("\n"));
        // The checker finds what it is for.
        let bad = "```text\nexolink render [--phase 0.25] [--wobble 3] --out FILE\n```\n";
        let found = super::readme_synopsis_problems(bad);
        assert!(found.iter().any(|p| p.contains("--phase 0.25")), "{found:?}");
        assert!(found.iter().any(|p| p.contains("no --wobble")), "{found:?}");
        assert!(
            found.iter().any(|p| p.contains("`exolink synth` is in no synopsis")),
            "{found:?}"
        );
    }

    #[test]
    fn every_command_line_the_readme_and_the_guide_give_is_one_the_program_takes() {
        let mut tried = 0;
        for path in ["README.md", "docs/guide.md"] {
            let text = read(path);
            let lines = super::shell_command_lines(&text);
            for words in &lines {
                if let Err(e) = super::command().try_get_matches_from(words) {
                    panic!("{path}: `{}` is refused by the program:\n{e}", words.join(" "));
                }
            }
            tried += lines.len();
        }
        // The README's walkthrough alone has seven; the guide's cluster lines more.
        assert!(tried >= 9, "only {tried} command lines found");
        // The checker finds what it is for.
        let bad = super::shell_command_lines("```sh\nexolink synth --wobble 3   # no such flag\n```\n");
        assert_eq!(bad.len(), 1);
        assert!(super::command().try_get_matches_from(&bad[0]).is_err());
    }

    #[test]
    fn the_command_reference_in_docs_is_the_programs() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/cli.md");
        let now = super::markdown();
        if std::env::var("UPDATE_DOCS").as_deref() == Ok("1") {
            std::fs::write(&path, &now).unwrap();
        }
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            on_disk == now,
            "docs/cli.md is not the program's reference: run `UPDATE_DOCS=1 cargo test --bin exolink reference`"
        );
        // Every command the program has is in it, with its options.
        for (cmd, option) in [
            ("exolink gait import", "--stride"),
            ("exolink procedure", "--hip-budget"),
            ("exolink bench", "--robust"),
            ("exolink atlas screen", "--seeds"),
        ] {
            let at = now.find(&format!("`{cmd}`")).unwrap_or_else(|| panic!("{cmd} missing"));
            let rest = &now[at..];
            let end = rest[1..].find("\n#").map_or(rest.len(), |e| e + 1);
            assert!(rest[..end].contains(&format!("`{option}")), "{cmd} lacks {option}");
        }
    }
}
