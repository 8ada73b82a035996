//! The figures as a reader sees them, checked on the SVG files `uavcj
//! figures` writes for every committed grid that has figures (each drawn
//! into a temp dir): one colour per learner from the palette, legends that
//! cover no data and show each series' dash and marker, coinciding curves
//! named, integer axes without ".0", labelled log axes with a tick at each
//! measured size, panels in size order, and the statistics the text quotes;
//! and on the committed SVGs too: each states a print width (3.5 or 7 in)
//! at which its text is ≥ 7 pt, its colours stay apart under deuteranopia
//! and protanopia, every IQM line has its interval band, and it is what the
//! code draws from the committed tables (not stale).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use uavcj::report::figures::palette::{self, Dash, Marker, Style};
use uavcj::report::{algorithm_keys, algorithm_label};

// ------------------------------------------------------------ SVG reading

/// One drawn element of a plotters SVG: its tag, attributes and text.
#[derive(Debug, Clone)]
struct El {
    tag: String,
    attrs: BTreeMap<String, String>,
    text: String,
}

impl El {
    fn num(&self, k: &str) -> f64 {
        self.attrs
            .get(k)
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    }
    fn color(&self) -> Option<&str> {
        let c = self
            .attrs
            .get("stroke")
            .filter(|s| s.as_str() != "none")
            .or_else(|| self.attrs.get("fill").filter(|s| s.as_str() != "none"));
        c.map(String::as_str)
    }
    /// The points of a polyline, polygon or line (empty otherwise).
    fn points(&self) -> Vec<(f64, f64)> {
        match self.tag.as_str() {
            "polyline" | "polygon" => self
                .attrs
                .get("points")
                .map(|p| {
                    p.split_whitespace()
                        .filter_map(|xy| {
                            let (x, y) = xy.split_once(',')?;
                            Some((x.parse().ok()?, y.parse().ok()?))
                        })
                        .collect()
                })
                .unwrap_or_default(),
            "line" => vec![
                (self.num("x1"), self.num("y1")),
                (self.num("x2"), self.num("y2")),
            ],
            "circle" => vec![(self.num("cx"), self.num("cy"))],
            "rect" => vec![
                (self.num("x"), self.num("y")),
                (
                    self.num("x") + self.num("width"),
                    self.num("y") + self.num("height"),
                ),
            ],
            _ => vec![],
        }
    }
}

fn parse_svg(svg: &str) -> Vec<El> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        if rest.starts_with('/') || rest.starts_with('?') || rest.starts_with('!') {
            continue;
        }
        let Some(end) = rest.find('>') else { break };
        let head = &rest[..end];
        let tag: String = head.chars().take_while(|c| c.is_alphanumeric()).collect();
        let mut attrs = BTreeMap::new();
        let mut a = &head[tag.len()..];
        while let Some(eq) = a.find("=\"") {
            let key = a[..eq].trim().to_string();
            let v = &a[eq + 2..];
            let Some(close) = v.find('"') else { break };
            attrs.insert(key, v[..close].to_string());
            a = &v[close + 1..];
        }
        rest = &rest[end + 1..];
        let mut text = String::new();
        if tag == "text" {
            let close = rest.find("</text>").unwrap_or(rest.len());
            text = rest[..close].trim().to_string();
            rest = &rest[close..];
        }
        out.push(El { tag, attrs, text });
    }
    out
}

/// A figure's SVG elements, by file stem, for one grid.
struct Grid {
    dir: PathBuf,
    figures: BTreeMap<String, Vec<El>>,
}

/// Every committed grid with a figures/ folder, drawn afresh into temp dirs.
fn grids() -> &'static [Grid] {
    static GRIDS: OnceLock<Vec<Grid>> = OnceLock::new();
    GRIDS.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
        let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
            .expect("results/")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join("figures").is_dir() && p.join("runs.parquet").exists())
            .collect();
        dirs.sort();
        assert!(
            !dirs.is_empty(),
            "no committed grid with figures under results/"
        );
        let tmp = std::env::temp_dir().join(format!("uavcj-figures-test-{}", std::process::id()));
        dirs.into_iter()
            .map(|dir| {
                let name = dir
                    .file_name()
                    .expect("dir name")
                    .to_string_lossy()
                    .to_string();
                let out = tmp.join(&name);
                let run = std::process::Command::new(env!("CARGO_BIN_EXE_uavcj"))
                    .args([
                        "figures",
                        dir.to_str().expect("utf-8"),
                        "--out",
                        out.to_str().expect("utf-8"),
                    ])
                    .output()
                    .expect("run uavcj figures");
                assert!(
                    run.status.success(),
                    "uavcj figures {name}: {}",
                    String::from_utf8_lossy(&run.stderr)
                );
                let mut figures = BTreeMap::new();
                for e in std::fs::read_dir(&out).expect("figures out").flatten() {
                    let p = e.path();
                    if p.extension().is_some_and(|x| x == "svg") {
                        let stem = p.file_stem().expect("stem").to_string_lossy().to_string();
                        let svg = std::fs::read_to_string(&p).expect("svg");
                        figures.insert(stem, parse_svg(&svg));
                    }
                }
                Grid { dir, figures }
            })
            .collect()
    })
}

fn each_figure(mut f: impl FnMut(&str, &str, &[El])) {
    for g in grids() {
        let grid = g
            .dir
            .file_name()
            .expect("name")
            .to_string_lossy()
            .to_string();
        for (name, els) in &g.figures {
            f(&grid, name, els);
        }
    }
}

fn texts(els: &[El]) -> impl Iterator<Item = &El> {
    els.iter().filter(|e| e.tag == "text")
}

// ------------------------------------------------------------ legends

/// The legend texts of a figure: left-anchored texts inside a legend box
/// (the rect drawn with opacity 0.6 and no fill).
fn legend_boxes(els: &[El]) -> Vec<(f64, f64, f64, f64)> {
    els.iter()
        .filter(|e| {
            e.tag == "rect"
                && e.attrs.get("opacity").map(String::as_str) == Some("0.6")
                && e.attrs.get("fill").map(String::as_str) == Some("none")
        })
        .map(|e| {
            let p = e.points();
            (p[0].0, p[0].1, p[1].0, p[1].1)
        })
        .collect()
}

fn inside(b: &(f64, f64, f64, f64), (x, y): (f64, f64)) -> bool {
    x >= b.0 && x <= b.2 && y >= b.1 && y <= b.3
}

/// The legend entry labelled `label`: the elements of its sample (left of
/// the text, on its line).
fn legend_sample<'a>(els: &'a [El], label: &str) -> Option<Vec<&'a El>> {
    let boxes = legend_boxes(els);
    let t = texts(els).find(|t| {
        t.text == label
            && t.attrs.get("text-anchor").map(String::as_str) == Some("start")
            && boxes.iter().any(|b| inside(b, (t.num("x"), t.num("y"))))
    })?;
    let (tx, ty) = (t.num("x"), t.num("y"));
    Some(
        els.iter()
            .filter(|e| e.tag != "text")
            .filter(|e| {
                let p = e.points();
                !p.is_empty()
                    && p.iter()
                        .all(|&(x, y)| x >= tx - 62.0 && x <= tx - 4.0 && (y - ty).abs() <= 14.0)
            })
            .collect(),
    )
}

/// Every label the palette styles, with its style: learners, M2AC threads
/// B0–B4, the uniform-random Red.
fn styled_labels() -> Vec<(String, Style)> {
    let mut v: Vec<(String, Style)> = palette::learners()
        .iter()
        .map(|(k, s)| (algorithm_label(k), *s))
        .collect();
    v.extend((0..5).map(|n| (format!("M2AC-B{n}"), palette::thread(n))));
    v.push(("uniform-random Red".into(), palette::uniform()));
    v
}

/// The learners' styles as they stood in a hand-kept palette table before
/// they were named on the `learners!` lines: deriving them changed no
/// committed figure.
/// The print palette, as the `learners!` lines name it: checked against
/// the derivation, so a change to either shows here.
const STYLES: [(&str, (u8, u8, u8), Dash, Marker); 10] = [
    ("m2ac", (0x1F, 0x77, 0xB4), Dash::Solid, Marker::Circle),
    ("mmd", (0xD5, 0x5E, 0x00), Dash::Solid, Marker::Square),
    ("lsvi", (0x1A, 0x98, 0x50), Dash::Solid, Marker::Plus),
    ("m2dqn-ds", (0x5E, 0x3C, 0x99), Dash::Solid, Marker::Triangle),
    ("m2dqn-ipm", (0xCC, 0x79, 0xA7), Dash::Dashed, Marker::InvTriangle),
    ("maql-ds", (0x33, 0x22, 0x88), Dash::Solid, Marker::Diamond),
    ("maql-ipm", (0x8C, 0x56, 0x4B), Dash::Dashed, Marker::Square),
    ("m2dqn-native", (0x8B, 0x45, 0x13), Dash::Solid, Marker::Star),
    ("maql-native", (0x99, 0x99, 0x33), Dash::Solid, Marker::Cross),
    ("m2dqn-factored", (0x00, 0x5F, 0x5F), Dash::Solid, Marker::Diamond),
];

#[test]
fn the_learners_have_the_print_palette() {
    for (key, rgb, dash, marker) in STYLES {
        let s = palette::learner(key);
        assert_eq!(
            (s.rgb, s.dash, s.marker, s.width, s.reference),
            (rgb, dash, marker, 3, false),
            "{key}"
        );
    }
    // Every learner of the report has a style, and only those.
    let learners: Vec<&str> = algorithm_keys()
        .iter()
        .copied()
        .filter(|k| !uavcj::report::is_reference_key(k))
        .collect();
    let styled: Vec<&str> = palette::learners().iter().map(|(k, _)| *k).collect();
    assert_eq!(styled, learners);
    // The pairs a reader compares differ in marker too.
    for (a, b) in [
        ("m2dqn-ds", "m2dqn-ipm"),
        ("maql-ds", "maql-ipm"),
        ("mmd", "lsvi"),
        ("m2dqn-native", "maql-native"),
    ] {
        assert_ne!(
            palette::learner(a).marker,
            palette::learner(b).marker,
            "{a} and {b} share a marker"
        );
    }
}

#[test]
fn each_learner_has_one_colour_and_references_are_grey() {
    let mut seen = std::collections::BTreeSet::new();
    for &(k, s) in palette::learners() {
        assert!(algorithm_keys().contains(&k), "{k} is not a report key");
        let (r, g, b) = s.rgb;
        assert!(
            !(r == g && g == b),
            "{k} is grey, the colour of reference rows"
        );
        assert!(seen.insert(s.rgb), "{k} shares its colour");
        assert!(!s.reference);
    }
    for n in 0..5 {
        let t = palette::thread(n);
        assert!(
            seen.insert(t.rgb),
            "thread B{n} shares a learner's or thread's colour"
        );
    }
    for s in [
        palette::uniform(),
        palette::mpe(),
        palette::vstar(),
        palette::bound(),
    ] {
        let (r, g, b) = s.rgb;
        assert!(
            r == g && g == b && s.reference,
            "reference {s:?} is not grey or black"
        );
    }
}

#[test]
fn legend_samples_have_the_palette_colour_dash_and_marker() {
    let mut checked = 0;
    each_figure(|grid, name, els| {
        for (label, style) in styled_labels() {
            let Some(sample) = legend_sample(els, &label) else {
                continue;
            };
            checked += 1;
            let want = style.hex();
            let colours: Vec<&str> = sample.iter().filter_map(|e| e.color()).collect();
            assert!(
                !colours.is_empty() && colours.iter().all(|c| *c == want),
                "{grid}/{name}: legend sample of {label} is {colours:?}, the palette says {want}"
            );
            let is_patch = sample
                .iter()
                .any(|e| e.tag == "rect" && e.num("width") >= 30.0);
            if is_patch {
                continue;
            }
            // The stroke: one segment when solid, several when dashed or dotted.
            let strokes: Vec<&&El> = sample
                .iter()
                .filter(|e| {
                    let p = e.points();
                    e.tag != "polygon"
                        && p.len() == 2
                        && (p[0].1 - p[1].1).abs() < 0.5
                        && (p[0].0 - p[1].0).abs() > 0.5
                })
                .collect();
            let long = strokes.iter().any(|e| {
                let p = e.points();
                (p[1].0 - p[0].0).abs() >= 40.0
            });
            match style.dash {
                Dash::Solid => assert!(long, "{grid}/{name}: {label}'s sample is not a solid line"),
                Dash::Dashed | Dash::Dotted => assert!(
                    strokes.len() >= 3 && !long,
                    "{grid}/{name}: {label}'s sample is not dashed ({} segments)",
                    strokes.len()
                ),
                Dash::None => {}
            }
            if style.marker != Marker::None {
                let marker = sample.iter().any(|e| {
                    matches!(e.tag.as_str(), "circle" | "polygon")
                        || e.points()
                            .iter()
                            .any(|p| (p.1 - e.points()[0].1).abs() > 0.5)
                        || (e.tag == "rect")
                });
                assert!(marker, "{grid}/{name}: {label}'s sample has no marker");
            }
        }
    });
    assert!(checked > 50, "only {checked} legend samples found");
}

#[test]
fn legends_cover_no_data() {
    each_figure(|grid, name, els| {
        let boxes = legend_boxes(els);
        // The heatmap and fig14's dot rows label their data in place.
        if name.starts_with("fig4") || name.starts_with("fig14") {
            return;
        }
        assert!(!boxes.is_empty(), "{grid}/{name}: no legend box");
        let samples: Vec<Vec<&El>> = texts(els)
            .filter(|t| boxes.iter().any(|b| inside(b, (t.num("x"), t.num("y")))))
            .filter_map(|t| legend_sample(els, &t.text))
            .collect();
        for e in els
            .iter()
            .filter(|e| matches!(e.tag.as_str(), "polyline" | "line" | "circle" | "polygon"))
        {
            let pts = e.points();
            let Some(last) = pts.last() else { continue };
            for b in &boxes {
                if !inside(b, *last) {
                    continue;
                }
                let in_sample = samples.iter().flatten().any(|s| std::ptr::eq(*s, e));
                assert!(
                    in_sample,
                    "{grid}/{name}: a {} ending at {last:?} lies under the legend box {b:?}",
                    e.tag
                );
            }
        }
    });
}

// ------------------------------------------------------------ axes

#[test]
fn integer_axes_print_integers() {
    each_figure(|grid, name, els| {
        // Fig. 4's cells print probabilities with two decimals (0.50, 1.00):
        // those are values, not ticks.
        let cell = |s: &str| name.starts_with("fig4") && s.len() == 4 && s.as_bytes()[1] == b'.';
        for t in texts(els).filter(|t| !cell(&t.text)) {
            let s = t
                .text
                .trim_end_matches(|c: char| c == '%' || c == ' ' || c.is_alphabetic() || c == 'µ');
            let numeric = !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_digit() || c == '.' || c == '-');
            if numeric && s.contains('.') {
                assert!(
                    !s.ends_with('0') && !s.ends_with('.'),
                    "{grid}/{name}: the tick label {:?} has a trailing zero",
                    t.text
                );
            }
        }
        // The whole-number axes (episodes, steps, sizes): each x tick label
        // belongs to the nearest axis description below it.
        let integer_axis = |desc: &str| {
            desc.contains("episode") || desc.contains("step t") || desc.contains("M = N")
        };
        let dy = |t: &El, v: &str| t.attrs.get("dy").map(String::as_str) == Some(v);
        let middle = |t: &El| t.attrs.get("text-anchor").map(String::as_str) == Some("middle");
        let descs: Vec<&El> = texts(els)
            .filter(|t| middle(t) && dy(t, "-0.5ex") && !t.attrs.contains_key("transform"))
            .collect();
        for t in
            texts(els).filter(|t| middle(t) && dy(t, "0.76em") && t.text.parse::<f64>().is_ok())
        {
            let (x, y) = (t.num("x"), t.num("y"));
            let desc = descs.iter().filter(|d| d.num("y") > y).min_by(|a, b| {
                let da = (a.num("x") - x).hypot(a.num("y") - y);
                let db = (b.num("x") - x).hypot(b.num("y") - y);
                da.total_cmp(&db)
            });
            if let Some(d) = desc
                && integer_axis(&d.text)
            {
                assert!(
                    !t.text.contains('.'),
                    "{grid}/{name}: x tick {:?} on the whole-number axis {:?}",
                    t.text,
                    d.text
                );
            }
        }
    });
}

fn has_unit(s: &str) -> bool {
    [" s", " ms", " µs", " ns"].iter().any(|u| s.ends_with(u))
        && s.split(' ')
            .next()
            .is_some_and(|n| n.parse::<f64>().is_ok())
}

#[test]
fn log_axes_have_labelled_ticks_and_one_at_each_measured_size() {
    let mut scale_figs = 0;
    each_figure(|grid, name, els| {
        let units = texts(els).filter(|t| has_unit(&t.text)).count();
        if name.starts_with("fig9")
            || name.starts_with("fig10")
            || name.starts_with("fig11")
            || name.starts_with("fig12")
        {
            assert!(
                units >= 3,
                "{grid}/{name}: {units} tick labels with a unit on its log axis"
            );
        }
        if name.starts_with("fig11") || name.starts_with("fig12") || name.starts_with("fig13") {
            scale_figs += 1;
            let dir = grids()
                .iter()
                .find(|g| g.dir.ends_with(grid))
                .expect("grid")
                .dir
                .clone();
            let results = uavcj::report::load(&dir).expect("load");
            let sizes: std::collections::BTreeSet<usize> = uavcj::report::scale::sizes(&results)
                .into_iter()
                .filter(|(_, (m, n))| m == n)
                .map(|(_, (m, _))| m)
                .collect();
            for m in sizes {
                assert!(
                    texts(els).any(|t| t.text == m.to_string()),
                    "{grid}/{name}: no tick at the measured size {m}"
                );
            }
            assert!(
                !texts(els).any(|t| t.text.starts_with("log₁₀") || t.text.starts_with("-3.0")),
                "{grid}/{name}: log₁₀ numbers instead of a labelled log axis"
            );
        }
    });
    assert!(scale_figs >= 3, "no scaling grid's figures were checked");
}

fn size_key(s: &str) -> (usize, usize) {
    uavcj::report::scale::size_of(s).map_or((usize::MAX, 0), |(m, n)| (m + n, m))
}

#[test]
fn panels_are_in_size_order_and_a_grid_beyond_four() {
    let mut multi = 0;
    each_figure(|grid, name, els| {
        if !name.starts_with("fig10") {
            return;
        }
        let dir = grids()
            .iter()
            .find(|g| g.dir.ends_with(grid))
            .expect("grid")
            .dir
            .clone();
        let results = uavcj::report::load(&dir).expect("load");
        let scenarios: std::collections::BTreeSet<String> =
            results.runs.iter().map(|r| r.scenario.clone()).collect();
        let scenario_of = |t: &str| t.split_once(": ").map_or(t, |(s, _)| s).to_string();
        let mut titles: Vec<(i64, i64, String)> = texts(els)
            .filter(|t| scenarios.contains(&scenario_of(&t.text)))
            .map(|t| (t.num("y") as i64, t.num("x") as i64, scenario_of(&t.text)))
            .collect();
        titles.sort();
        let keys: Vec<(usize, usize)> = titles.iter().map(|t| size_key(&t.2)).collect();
        assert!(
            keys.windows(2).all(|w| w[0] <= w[1]),
            "{grid}/{name}: panels not in size order: {:?}",
            titles.iter().map(|t| &t.2).collect::<Vec<_>>()
        );
        let rows: std::collections::BTreeSet<i64> = titles.iter().map(|t| t.0).collect();
        if titles.len() > 4 {
            multi += 1;
            assert!(
                rows.len() > 1,
                "{grid}/{name}: {} panels in one row",
                titles.len()
            );
        }
    });
    assert!(multi > 0, "no figure with more than four panels checked");
}

// ------------------------------------------------------------ content

fn figure<'a>(grid: &str, name: &str) -> Option<&'a [El]> {
    grids()
        .iter()
        .find(|g| g.dir.ends_with(grid))
        .and_then(|g| g.figures.get(name))
        .map(Vec::as_slice)
}

/// Whether the figure says `needle`, in one text or across wrapped lines.
fn has_text(els: &[El], needle: &str) -> bool {
    let all: Vec<&str> = texts(els).map(|t| t.text.as_str()).collect();
    all.join(" ").contains(needle)
}

#[test]
fn coinciding_curves_are_named() {
    let fig7 = figure("table4", "fig7_decision_3v3").expect("table4 fig7");
    assert!(has_text(fig7, "Coinciding curves"));
    assert!(
        has_text(fig7, "M2AC-B0 = M2AC-B2 by symmetry"),
        "B0 = B2 not named in Fig. 7"
    );
    assert!(has_text(
        fig7,
        "exact equilibrium (MPE) = M2AC decision vs equilibrium"
    ));
    let fig3 = figure("table4", "fig3_training_3v3").expect("table4 fig3");
    assert!(
        has_text(fig3, "M2AC-B0 = M2AC-B2"),
        "B0 = B2 not named in Fig. 3"
    );
    // Anywhere: two data lines drawn on the same pixels in different
    // colours are named as coinciding.
    each_figure(|grid, name, els| {
        let boxes = legend_boxes(els);
        let lines: Vec<(&str, Vec<(f64, f64)>)> = els
            .iter()
            .filter(|e| e.tag == "polyline" && e.num("stroke-width") >= 2.0)
            .filter(|e| e.points().len() > 5 && !boxes.iter().any(|b| inside(b, e.points()[0])))
            .map(|e| (e.color().unwrap_or(""), e.points()))
            .collect();
        for (i, a) in lines.iter().enumerate() {
            for b in &lines[i + 1..] {
                if a.0 != b.0 && a.1 == b.1 {
                    assert!(
                        has_text(els, "Coinciding curves"),
                        "{grid}/{name}: {} and {} lines coincide unnamed",
                        a.0,
                        b.0
                    );
                }
            }
        }
    });
}

#[test]
fn fig9_shows_the_median_with_p5_p99_whiskers_and_grey_references() {
    let mut n = 0;
    each_figure(|grid, name, els| {
        if !name.starts_with("fig9") {
            return;
        }
        n += 1;
        assert!(
            has_text(els, "median, whisker p5–p99"),
            "{grid}/{name}: statistic not said"
        );
        assert!(
            !els.iter().any(|e| e.tag == "rect" && e.num("height") > 60.0 && e.num("width") < 60.0),
            "{grid}/{name}: a bar on the log axis"
        );
        for label in ["uniform-random Red (reference)", "MPE lookup (reference)"] {
            if let Some(s) = legend_sample(els, label) {
                assert!(
                    s.iter().filter_map(|e| e.color()).all(|c| {
                        let v = u32::from_str_radix(c.trim_start_matches('#'), 16).unwrap_or(1);
                        let (r, g, b) = (v >> 16, (v >> 8) & 255, v & 255);
                        r == g && g == b
                    }),
                    "{grid}/{name}: {label} is not grey"
                );
            }
        }
    });
    assert!(n > 0);
}

#[test]
fn fig10_has_the_texts_statistic_clock_and_levels() {
    let mut n = 0;
    each_figure(|grid, name, els| {
        if !name.starts_with("fig10") {
            return;
        }
        n += 1;
        assert!(
            has_text(els, "IQM over") && has_text(els, "with its 95 % bootstrap band"),
            "{grid}/{name}: statistic not said"
        );
        assert!(
            has_text(els, "seeds per learner and size"),
            "{grid}/{name}: n not said"
        );
        assert!(
            has_text(els, "training CPU seconds"),
            "{grid}/{name}: not CPU seconds"
        );
        assert!(
            legend_sample(els, "1 % of V*₀").is_some(),
            "{grid}/{name}: no 1 % line"
        );
        let dir = grids()
            .iter()
            .find(|g| g.dir.ends_with(grid))
            .expect("grid")
            .dir
            .clone();
        let results = uavcj::report::load(&dir).expect("load");
        if results.runs.iter().any(|r| r.algorithm == "uniform") {
            assert!(
                legend_sample(els, "uniform-random Red").is_some(),
                "{grid}/{name}: no uniform-random Red line"
            );
        }
    });
    assert!(n > 0);
}

#[test]
fn figs_3_7_8_show_vstar_and_the_decision_against_a_best_responding_blue() {
    let fig3 = figure("table4", "fig3_training_3v3").expect("fig3");
    assert!(
        legend_sample(fig3, "V*₀, the exact value at s₀").is_some(),
        "Fig. 3 has no V*₀"
    );
    for name in ["fig7_decision_3v3", "fig8_decision_4v4_5v5"] {
        let f = figure("table4", name).expect(name);
        assert!(has_text(f, "V*₀, the exact value"), "{name}: no V*₀");
        assert!(
            has_text(f, "M2AC decision vs best-responding Blue"),
            "{name}: no best-responding Blue"
        );
        assert!(has_text(f, "M2AC decision vs equilibrium Blue"), "{name}");
    }
}

/// `2 ms` → 0.002.
fn seconds(label: &str) -> Option<f64> {
    let (n, unit) = label.split_once(' ')?;
    let n: f64 = n.parse().ok()?;
    let f = match unit {
        "s" => 1.0,
        "ms" => 1e-3,
        "µs" => 1e-6,
        "ns" => 1e-9,
        _ => return None,
    };
    Some(n * f)
}

#[test]
fn fig9_marks_the_median_of_every_sample() {
    use uavcj::report::algorithm_key;
    use uavcj::report::select::{decision_samples_s, is_default_axes};
    let dir = grids()
        .iter()
        .find(|g| g.dir.ends_with("table4"))
        .expect("table4")
        .dir
        .clone();
    let els = figure("table4", "fig9_decision_time").expect("fig9");
    let results = uavcj::report::load(&dir).expect("load");
    // The log axis from its labelled ticks: log₁₀ seconds = a + b·pixel.
    let ticks: Vec<(f64, f64)> = texts(els)
        .filter(|t| t.attrs.get("text-anchor").map(String::as_str) == Some("end"))
        .filter_map(|t| Some((t.num("y"), seconds(&t.text)?.log10())))
        .collect();
    assert!(ticks.len() >= 3, "{ticks:?}");
    let (p0, p1) = (ticks[0], ticks[ticks.len() - 1]);
    let b = (p1.1 - p0.1) / (p1.0 - p0.0);
    let value = |y: f64| 10f64.powf(p0.1 + b * (y - p0.0));
    let boxes = legend_boxes(els);
    let order: Vec<String> = uavcj::report::scale::sizes(&results)
        .into_iter()
        .map(|(s, _)| s)
        .collect();
    let mut checked = 0;
    for &(key, style) in palette::learners() {
        // The median bars: 24 px horizontal strokes in the learner's colour
        // (the whisker caps are 10 px, a star's arms 20).
        let mut bars: Vec<&El> = els
            .iter()
            .filter(|e| {
                let p = e.points();
                e.tag == "polyline"
                    && e.color() == Some(style.hex().as_str())
                    && p.len() == 2
                    && p[0].1 == p[1].1
                    && ((p[1].0 - p[0].0).abs() - 24.0).abs() < 0.5
            })
            .filter(|e| !boxes.iter().any(|bx| inside(bx, e.points()[0])))
            .collect();
        bars.sort_by(|a, b| a.points()[0].0.total_cmp(&b.points()[0].0));
        let sizes: Vec<&String> = order
            .iter()
            .filter(|s| {
                results.runs.iter().any(|r| {
                    &r.scenario == *s
                        && algorithm_key(r) == key
                        && is_default_axes(&r.axes)
                })
            })
            .collect();
        assert_eq!(
            bars.len(),
            sizes.len(),
            "{key}: bars {} for sizes {sizes:?}",
            bars.len()
        );
        for (bar, s) in bars.iter().zip(sizes) {
            let runs: Vec<&uavcj::store::RunRecord> = results
                .runs
                .iter()
                .filter(|r| {
                    &r.scenario == s
                        && algorithm_key(r) == key
                        && is_default_axes(&r.axes)
                })
                .collect();
            let samples = decision_samples_s(&results, &runs);
            let median = uavcj::stats::quantile(&samples, 0.5);
            let drawn = value(bar.points()[0].1);
            assert!(
                (drawn / median).log10().abs() < 0.03,
                "{key} {s}: median bar at {drawn:.3e} s, median {median:.3e} s"
            );
            checked += 1;
        }
    }
    assert!(checked >= 20, "{checked} medians checked");
}

#[test]
fn fig10_prints_m2acs_end_exploitability_at_its_iqm() {
    use uavcj::report::quality::checkpoints;
    let dir = grids()
        .iter()
        .find(|g| g.dir.ends_with("table4"))
        .expect("table4")
        .dir
        .clone();
    let els = figure("table4", "fig10_exploitability_vs_time").expect("fig10");
    let results = uavcj::report::load(&dir).expect("load");
    for size in ["3v3", "4v4", "5v5"] {
        let ends: Vec<f64> = results
            .runs
            .iter()
            .filter(|r| {
                r.scenario == size
                    && r.algorithm == "m2ac"
                    && uavcj::report::select::is_default_axes(&r.axes)
            })
            .filter_map(|r| {
                checkpoints(&results, r)
                    .last()
                    .map(|c| 100.0 * c.exploitability)
            })
            .collect();
        let want = format!("end {:.1} %", uavcj::stats::iqm(&ends));
        assert!(
            texts(els).any(|t| t.text == want),
            "{size}: no {want} at M2AC's end point"
        );
    }
}

// ------------------------------------------------------------ print size

/// (stated width in inches, smallest text in points at that width) of an
/// SVG: its `<svg width="7in" viewBox="0 0 W H">` and every `font-size`.
fn print_size(els: &[El]) -> Result<(f64, f64), String> {
    let svg = els.first().filter(|e| e.tag == "svg").ok_or("no <svg> element first")?;
    let w = svg.attrs.get("width").ok_or("no width")?;
    let inches: f64 = w
        .strip_suffix("in")
        .ok_or_else(|| format!("width {w:?} is not in inches"))?
        .parse()
        .map_err(|_| format!("width {w:?}"))?;
    let view = svg.attrs.get("viewBox").ok_or("no viewBox")?;
    let px: f64 = view
        .split_whitespace()
        .nth(2)
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| format!("viewBox {view:?}"))?;
    let smallest = texts(els)
        .map(|t| t.num("font-size"))
        .fold(f64::INFINITY, f64::min);
    if !smallest.is_finite() {
        return Err("no text with a font-size".into());
    }
    Ok((inches, smallest * inches * 72.0 / px))
}

fn assert_print_legible(what: &str, els: &[El]) {
    let (inches, smallest) = print_size(els).unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        inches == 3.5 || inches == 7.0,
        "{what}: stated width {inches} in, not a column (3.5 in) or a page (7 in)"
    );
    assert!(
        smallest >= 7.0 - 1e-9,
        "{what}: its smallest text is {smallest:.2} pt at {inches} in (at least 7 pt)"
    );
}

/// Every committed SVG: each grid's `results/*/figures/` and the report's
/// own `figures/`.
fn committed_svgs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut dirs = vec![root.join("figures")];
    for d in std::fs::read_dir(root.join("results")).expect("results/").flatten() {
        dirs.push(d.path().join("figures"));
    }
    let mut out = Vec::new();
    for d in dirs {
        let Ok(files) = std::fs::read_dir(&d) else {
            continue;
        };
        out.extend(
            files
                .flatten()
                .map(|f| f.path())
                .filter(|p| p.extension().is_some_and(|x| x == "svg")),
        );
    }
    out.sort();
    assert!(!out.is_empty(), "no committed SVG");
    out
}

#[test]
fn every_committed_svg_is_legible_at_its_print_width() {
    for p in committed_svgs() {
        let svg = std::fs::read_to_string(&p).expect("svg");
        assert_print_legible(&p.display().to_string(), &parse_svg(&svg));
    }
}

#[test]
fn every_figure_drawn_is_legible_at_its_print_width() {
    each_figure(|grid, name, els| assert_print_legible(&format!("{grid}/{name}"), els));
}

#[test]
fn the_print_check_fails_a_page_wide_figure_with_small_text() {
    let svg = r#"<svg width="7in" height="3in" viewBox="0 0 2800 1200" xmlns="http://www.w3.org/2000/svg">
<text x="1" y="1" font-size="20">tick</text>
</svg>"#;
    // 20 px of 2800 px across 7 in: 20 * 7 * 72 / 2800 = 3.6 pt.
    let (inches, smallest) = print_size(&parse_svg(svg)).expect("parsed");
    assert_eq!(inches, 7.0);
    assert!((smallest - 3.6).abs() < 1e-9);
    let px_sized = r#"<svg width="1400" height="600" viewBox="0 0 1400 600"><text font-size="30">x</text></svg>"#;
    assert!(print_size(&parse_svg(px_sized)).is_err());
}

// ------------------------------------------------------------ colour vision

/// sRGB channel to linear light.
fn linear(c: u8) -> f64 {
    let c = c as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// WCAG contrast ratio of a colour on white.
fn contrast_on_white(rgb: (u8, u8, u8)) -> f64 {
    let (r, g, b) = (linear(rgb.0), linear(rgb.1), linear(rgb.2));
    let l = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    1.05 / (l + 0.05)
}

/// Machado, Oliveira and Fernandes (2009) at severity 1, on linear RGB.
const DEUTERANOPIA: [[f64; 3]; 3] = [
    [0.367322, 0.860646, -0.227968],
    [0.280085, 0.672501, 0.047413],
    [-0.011820, 0.042940, 0.968881],
];
const PROTANOPIA: [[f64; 3]; 3] = [
    [0.152286, 1.052583, -0.204868],
    [0.114503, 0.786281, 0.099216],
    [-0.003882, -0.048116, 1.051998],
];

/// CIELAB (D65) of linear RGB.
fn lab([r, g, b]: [f64; 3]) -> [f64; 3] {
    let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
    let f = |t: f64| {
        if t > 0.008856 {
            t.cbrt()
        } else {
            7.787 * t + 16.0 / 116.0
        }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// The colour as seen with normal vision, deuteranopia and protanopia.
fn views(rgb: (u8, u8, u8)) -> [[f64; 3]; 3] {
    let l = [linear(rgb.0), linear(rgb.1), linear(rgb.2)];
    let sim = |m: &[[f64; 3]; 3]| {
        let mut o = [0.0; 3];
        for (i, row) in m.iter().enumerate() {
            o[i] = (row[0] * l[0] + row[1] * l[1] + row[2] * l[2]).clamp(0.0, 1.0);
        }
        o
    };
    [lab(l), lab(sim(&DEUTERANOPIA)), lab(sim(&PROTANOPIA))]
}

/// The smallest CIELAB ΔE between two colours over the three views.
fn delta_e(a: (u8, u8, u8), b: (u8, u8, u8)) -> f64 {
    let (va, vb) = (views(a), views(b));
    (0..3)
        .map(|i| {
            (0..3)
                .map(|k| (va[i][k] - vb[i][k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Apart enough to tell at a glance (ΔE 2.3 is a just-noticeable one).
const MIN_DELTA_E: f64 = 10.0;

fn rgb_of(hex: &str) -> Option<(u8, u8, u8)> {
    let v = u32::from_str_radix(hex.strip_prefix('#')?, 16).ok()?;
    Some(((v >> 16) as u8, (v >> 8) as u8, v as u8))
}

fn is_grey((r, g, b): (u8, u8, u8)) -> bool {
    r == g && g == b
}

#[test]
fn the_colour_vision_check_tells_red_from_green_only_with_normal_vision() {
    // Pure red and a green of its lightness: far apart to normal vision,
    // near under deuteranopia, which the check must catch.
    let (red, green) = ((0xD6, 0x27, 0x28), (0x2C, 0xA0, 0x2C));
    let [n_red, d_red, _] = views(red);
    let [n_green, d_green, _] = views(green);
    let dist = |a: [f64; 3], b: [f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    assert!(dist(n_red, n_green) > 80.0);
    assert!(dist(d_red, d_green) < dist(n_red, n_green) / 3.0);
    // White on white has contrast 1, black 21.
    assert!((contrast_on_white((255, 255, 255)) - 1.0).abs() < 1e-9);
    assert!((contrast_on_white((0, 0, 0)) - 21.0).abs() < 1e-9);
}

#[test]
fn every_colour_has_three_to_one_contrast_on_white() {
    let mut all: Vec<(String, Style)> = palette::learners()
        .iter()
        .map(|(k, s)| (k.to_string(), *s))
        .collect();
    all.extend((0..5).map(|n| (format!("thread B{n}"), palette::thread(n))));
    all.extend([
        ("uniform".to_string(), palette::uniform()),
        ("mpe".to_string(), palette::mpe()),
        ("V*".to_string(), palette::vstar()),
        ("bound".to_string(), palette::bound()),
    ]);
    for (what, s) in all {
        let c = contrast_on_white(s.rgb);
        assert!(c >= 3.0, "{what} {}: contrast {c:.2}:1 on white", s.hex());
    }
}

#[test]
fn learner_and_thread_colours_stay_apart_under_colour_blindness() {
    let mut all: Vec<(String, (u8, u8, u8))> = palette::learners()
        .iter()
        .map(|(k, s)| (k.to_string(), s.rgb))
        .collect();
    all.extend((0..5).map(|n| (format!("thread B{n}"), palette::thread(n).rgb)));
    let refs = [palette::uniform(), palette::mpe(), palette::vstar()];
    for (i, (a, ca)) in all.iter().enumerate() {
        for (b, cb) in &all[i + 1..] {
            let d = delta_e(*ca, *cb);
            assert!(d >= MIN_DELTA_E, "{a} and {b}: ΔE {d:.1}");
        }
        for r in refs {
            let d = delta_e(*ca, r.rgb);
            assert!(d >= MIN_DELTA_E, "{a} and reference {}: ΔE {d:.1}", r.hex());
        }
    }
}

/// The colours of a figure's legend samples (greys and white aside).
fn legend_colours(els: &[El]) -> Vec<(u8, u8, u8)> {
    let boxes = legend_boxes(els);
    let mut out: Vec<(u8, u8, u8)> = els
        .iter()
        .filter(|e| e.tag != "text")
        .filter(|e| e.points().first().is_some_and(|p| boxes.iter().any(|b| inside(b, *p))))
        .filter_map(|e| e.color().and_then(rgb_of))
        .filter(|c| *c != (255, 255, 255))
        .collect();
    out.sort();
    out.dedup();
    out
}

fn assert_colours_apart(what: &str, els: &[El]) {
    let colours = legend_colours(els);
    for (i, a) in colours.iter().enumerate() {
        for b in &colours[i + 1..] {
            if is_grey(*a) && is_grey(*b) {
                continue; // reference lines: told apart by their dash
            }
            let d = delta_e(*a, *b);
            assert!(
                d >= MIN_DELTA_E,
                "{what}: legend colours {a:?} and {b:?} are ΔE {d:.1} apart under colour blindness"
            );
        }
    }
}

#[test]
fn no_figure_has_colours_a_colour_blind_reader_cannot_tell_apart() {
    each_figure(|grid, name, els| assert_colours_apart(&format!("{grid}/{name}"), els));
    for p in committed_svgs() {
        let svg = std::fs::read_to_string(&p).expect("svg");
        assert_colours_apart(&p.display().to_string(), &parse_svg(&svg));
    }
}

/// Every line of the IQM figures (10, 12, 13) carries its interval: a band
/// polygon in its colour.
#[test]
fn every_iqm_line_is_drawn_with_its_interval() {
    let mut checked = 0;
    each_figure(|grid, name, els| {
        if !["fig10", "fig12", "fig13"].iter().any(|f| name.starts_with(f)) {
            return;
        }
        let boxes = legend_boxes(els);
        let bands: std::collections::BTreeSet<&str> = els
            .iter()
            .filter(|e| e.tag == "polygon" && e.attrs.get("opacity").is_some_and(|o| o != "1"))
            .filter_map(|e| e.attrs.get("fill").map(String::as_str))
            .collect();
        for &(key, style) in palette::learners() {
            let hex = style.hex();
            let drawn = els.iter().any(|e| {
                e.tag == "polyline"
                    && e.color() == Some(hex.as_str())
                    && e.points().len() > 2
                    && !boxes.iter().any(|b| inside(b, e.points()[0]))
            });
            if drawn {
                assert!(
                    bands.contains(hex.as_str()),
                    "{grid}/{name}: {key} is drawn without its interval band"
                );
                checked += 1;
            }
        }
    });
    assert!(checked > 0, "no IQM line checked");
}

/// The committed figures are what the code draws from the committed tables
/// (`uavcj figures results/<grid>` regenerates them).
#[test]
fn committed_figures_are_the_ones_the_tables_draw() {
    for g in grids() {
        let committed = g.dir.join("figures");
        let mut names: Vec<String> = std::fs::read_dir(&committed)
            .expect("figures/")
            .flatten()
            .map(|f| f.path())
            .filter(|p| p.extension().is_some_and(|x| x == "svg"))
            .map(|p| p.file_stem().expect("stem").to_string_lossy().to_string())
            .collect();
        names.sort();
        let drawn: Vec<String> = g.figures.keys().cloned().collect();
        assert_eq!(names, drawn, "{}: committed figures differ", committed.display());
    }
    // The report's figures/ are results/table4's.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for f in std::fs::read_dir(root.join("figures")).expect("figures/").flatten() {
        let p = f.path();
        let twin = root.join("results/table4/figures").join(p.file_name().expect("name"));
        assert!(
            std::fs::read(&p).ok() == std::fs::read(&twin).ok(),
            "{} is not results/table4's",
            p.display()
        );
    }
    let tmp = std::env::temp_dir().join(format!("uavcj-figures-test-{}", std::process::id()));
    for g in grids() {
        let grid = g.dir.file_name().expect("name");
        for name in g.figures.keys() {
            let file = format!("{name}.svg");
            let fresh = std::fs::read_to_string(tmp.join(grid).join(&file)).expect("fresh svg");
            let committed = std::fs::read_to_string(g.dir.join("figures").join(&file)).expect("svg");
            assert!(
                fresh == committed,
                "{}/figures/{file} is stale: `uavcj figures {}` draws it differently",
                g.dir.display(),
                g.dir.display()
            );
        }
    }
}
