//! SVG drawings (plotters' SVG backend, no system libraries): a grid task drawn like the
//! paper's Figure 3 ([`task_svg`]), a learned policy per DFA layer over ȳ
//! ([`policy_svg`]) and the μ sweep of Figure 5 ([`line_plot_svg`]).
//!
//! ```text
//!        1   2   3  …            ┌─┐ 1.0
//!   1  [.91][ Y ][.88]           │ │       cells coloured by ȳ (viridis), value printed
//!   2  [B.9][.93][ R ]           │ │       R: obstacle (hatched), Y/1/2/B: the map's marks
//!   …     ╰──── demonstrations ──┘ 0.0     one polyline per demonstration, offset a little
//! ```
//!
//! Both functions return the SVG document as a string; writing it is the caller's job.

use mdp::{Grid, Trajectory};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Viridis at nine evenly spaced stops (from matplotlib's table), interpolated linearly.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The viridis colour of `v` ∈ [0, 1] (clamped; NaN is drawn as grey).
pub fn viridis(v: f64) -> RGBColor {
    if v.is_nan() {
        return RGBColor(160, 160, 160);
    }
    let x = v.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let t = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + t * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Colours of the demonstrations' paths (cycled), chosen to stand out on viridis.
const PATH_COLOURS: [RGBColor; 6] = [
    RGBColor(255, 255, 255),
    RGBColor(255, 127, 14),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(214, 39, 40),
    RGBColor(188, 189, 34),
];

const DARK_RED: RGBColor = RGBColor(140, 20, 20);
const YELLOW_FILL: RGBColor = RGBColor(250, 215, 60);
const GREEN_MARK: RGBColor = RGBColor(26, 152, 80);
const BLUE_MARK: RGBColor = RGBColor(33, 102, 172);

/// What a cell of the map is, from its labels.
#[derive(Clone, Debug, PartialEq)]
enum Kind {
    /// Labelled `r`.
    Obstacle,
    /// Labelled `y`.
    Yellow,
    /// Labelled `g…`: the mark is what follows the `g` (`1`, `2`).
    Green(String),
    /// Labelled `b`.
    Blue,
    /// Anything else: the map character when it is not `.`.
    Plain(Option<char>),
}

fn kind(grid: &Grid, s: usize) -> Kind {
    let labels = grid.labels(s);
    let has = |l: &str| labels.iter().any(|x| x == l);
    if has("r") {
        Kind::Obstacle
    } else if has("y") {
        Kind::Yellow
    } else if let Some(g) = labels.iter().find(|l| l.starts_with('g')) {
        let mark = g[1..].to_string();
        Kind::Green(if mark.is_empty() { "G".into() } else { mark })
    } else if has("b") {
        Kind::Blue
    } else {
        let c = grid.cells()[s];
        Kind::Plain((c != '.').then_some(c))
    }
}

/// A probability as printed inside a cell: two decimals, or one significant digit in
/// scientific notation below 0.01.
fn cell_text(v: f64) -> String {
    if v.is_nan() {
        "?".into()
    } else if v == 0.0 {
        "0".into()
    } else if v >= 0.01 {
        format!("{v:.2}")
    } else {
        format!("{v:.0e}")
    }
}

/// Text in a drawing: `size` in pixels, anchored at (`h`, `v`).
fn text_style(size: f64, colour: RGBColor, h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle {
        font: ("sans-serif", size).into_font(),
        color: colour.to_backend_color(),
        pos: Pos::new(h, v),
    }
}

/// [`text_style`] in bold.
fn bold_style(size: f64, colour: RGBColor, h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle {
        font: ("sans-serif", size, FontStyle::Bold).into_font(),
        ..text_style(size, colour, h, v)
    }
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Draws on a fresh SVG of `size`, returning the document (a drawing error, which the SVG
/// string backend does not produce, yields the part drawn so far).
fn with_svg(size: (u32, u32), draw: impl FnOnce(&Area<'_>) -> Result<(), String>) -> String {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        let _ = root.fill(&WHITE);
        let _ = draw(&root);
        let _ = root.present();
    }
    out
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// The grid drawn like the paper's Figure 3.
///
/// With `values` (one per cell, row-major; `None` for cells outside S_I) each cell is
/// coloured by its probability with a viridis colour bar, and the value is printed when
/// the grid has at most 12 rows and columns. Obstacles (`r`) are hatched dark red with
/// `R`; yellow (`y`) is `Y`, greens (`g1`, `g2`) `1`, `2`, and the start (`b`) `B`.
/// The demonstrations are polylines through the cell centres, one colour each, offset
/// by a few pixels from each other so that shared stretches stay visible. Without
/// `values`: the map with its marks and the demonstrations (`ltl-irl show --svg`).
pub fn task_svg(
    grid: &Grid,
    demos: &[Trajectory],
    values: Option<&[Option<f64>]>,
    title: &str,
) -> String {
    let (n_rows, n_cols) = (grid.n_rows(), grid.n_cols());
    let small = n_rows <= 12 && n_cols <= 12;
    let cell: i32 = if small { 44 } else { (560 / n_rows.max(n_cols).max(1) as i32).max(6) };
    let (left, top) = (34, 52);
    let bar_w = if values.is_some() { 96 } else { 0 };
    let legend_h = if demos.is_empty() { 12 } else { 34 };
    let (gw, gh) = (cell * n_cols as i32, cell * n_rows as i32);
    let size = ((left + gw + bar_w + 16) as u32, (top + gh + legend_h) as u32);
    let values = values.filter(|v| v.len() == grid.n_states());
    with_svg(size, |root| {
        root.draw(&Text::new(
            title.to_string(),
            (left, 8),
            text_style(16.0, BLACK, HPos::Left, VPos::Top),
        ))
        .map_err(err)?;
        let label = text_style(11.0, BLACK, HPos::Center, VPos::Center);
        if small {
            for c in 0..n_cols {
                let x = left + c as i32 * cell + cell / 2;
                root.draw(&Text::new(format!("{}", c + 1), (x, top - 9), label.clone()))
                    .map_err(err)?;
            }
            for r in 0..n_rows {
                let y = top + r as i32 * cell + cell / 2;
                root.draw(&Text::new(format!("{}", r + 1), (left - 14, y), label.clone()))
                    .map_err(err)?;
            }
        }
        // Cells, then the demonstrations, then the cells' text on top of both.
        for text_pass in [false, true] {
            for s in 0..grid.n_states() {
                let (r, c) = grid.row_col(s);
                let (x0, y0) = (left + (c as i32 - 1) * cell, top + (r as i32 - 1) * cell);
                let v = values.and_then(|v| v[s]);
                draw_cell(root, grid, s, (x0, y0), cell, v, small, text_pass)?;
            }
            if !text_pass {
                root.draw(&Rectangle::new(
                    [(left, top), (left + gw, top + gh)],
                    BLACK.stroke_width(1),
                ))
                .map_err(err)?;
                draw_demos(root, grid, demos, (left, top), cell)?;
            }
        }
        if values.is_some() {
            draw_colour_bar(root, (left + gw + 22, top), gh)?;
        }
        Ok(())
    })
}

/// One cell: fill, hatching and outlines (`text_pass` false), or its marks and printed
/// value (`text_pass` true, drawn over the demonstrations).
fn draw_cell(
    root: &Area<'_>,
    grid: &Grid,
    s: usize,
    (x0, y0): (i32, i32),
    cell: i32,
    value: Option<f64>,
    small: bool,
    text_pass: bool,
) -> Result<(), String> {
    let k = kind(grid, s);
    // Text colour that reads on the cell's fill.
    let on_fill = if value.is_some_and(|v| v.is_nan() || v < 0.55) { WHITE } else { BLACK };
    if text_pass {
        return draw_cell_text(root, &k, (x0, y0), cell, value, small, on_fill);
    }
    let fill = match (&k, value) {
        (_, Some(v)) => viridis(v),
        (Kind::Obstacle, None) => RGBColor(244, 214, 214),
        (Kind::Yellow, None) => YELLOW_FILL,
        (Kind::Green(_), None) => RGBColor(199, 233, 192),
        (Kind::Blue, None) => RGBColor(198, 219, 239),
        (Kind::Plain(_), None) => RGBColor(250, 250, 250),
    };
    root.draw(&Rectangle::new([(x0, y0), (x0 + cell, y0 + cell)], fill.filled())).map_err(err)?;
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + cell, y0 + cell)],
        RGBColor(200, 200, 200).stroke_width(1),
    ))
    .map_err(err)?;
    let inset_outline = |colour: RGBColor, width: i32| -> Result<(), String> {
        for i in 1..=width {
            root.draw(&Rectangle::new(
                [(x0 + i, y0 + i), (x0 + cell - i, y0 + cell - i)],
                colour.stroke_width(1),
            ))
            .map_err(err)?;
        }
        Ok(())
    };
    match &k {
        Kind::Obstacle => {
            // Hatching: diagonals every cell/4 pixels, clipped to the cell.
            let step = (cell / 4).max(3);
            let mut d = step;
            while d < 2 * cell {
                let (a, b) = if d <= cell {
                    ((x0, y0 + d), (x0 + d, y0))
                } else {
                    ((x0 + d - cell, y0 + cell), (x0 + cell, y0 + d - cell))
                };
                root.draw(&PathElement::new(vec![a, b], DARK_RED.mix(0.6).stroke_width(1)))
                    .map_err(err)?;
                d += step;
            }
            inset_outline(DARK_RED, 2)
        }
        Kind::Yellow => inset_outline(RGBColor(150, 120, 0), 2),
        Kind::Green(_) => inset_outline(GREEN_MARK, 3),
        Kind::Blue => inset_outline(BLUE_MARK, 3),
        Kind::Plain(_) => Ok(()),
    }
}

/// The marks (`R`, `Y`, `1`, `2`, `B`, other map characters) and the printed value of a
/// cell; only on grids of at most 12×12.
fn draw_cell_text(
    root: &Area<'_>,
    k: &Kind,
    (x0, y0): (i32, i32),
    cell: i32,
    value: Option<f64>,
    small: bool,
    on_fill: RGBColor,
) -> Result<(), String> {
    if !small {
        return Ok(());
    }
    let big = (cell as f64 * 0.42).max(6.0);
    let corner = (cell as f64 * 0.26).max(5.0);
    let mark_big = |text: &str, colour: RGBColor| -> Result<(), String> {
        // A light disc keeps the mark readable where a demonstration crosses it.
        if !matches!(k, Kind::Obstacle) {
            let r = (cell as f64 * 0.27) as i32;
            root.draw(&Circle::new((x0 + cell / 2, y0 + cell / 2), r, WHITE.mix(0.8).filled()))
                .map_err(err)?;
        }
        root.draw(&Text::new(
            text.to_string(),
            (x0 + cell / 2, y0 + cell / 2),
            bold_style(big, colour, HPos::Center, VPos::Center),
        ))
        .map_err(err)
    };
    let mark_corner = |text: &str| -> Result<(), String> {
        root.draw(&Text::new(
            text.to_string(),
            (x0 + 5, y0 + 4),
            bold_style(corner, on_fill, HPos::Left, VPos::Top),
        ))
        .map_err(err)
    };
    match k {
        Kind::Obstacle => mark_big("R", DARK_RED)?,
        Kind::Yellow => mark_big("Y", BLACK)?,
        Kind::Green(m) if value.is_some() => mark_corner(m)?,
        Kind::Green(m) => mark_big(m, GREEN_MARK)?,
        Kind::Blue if value.is_some() => mark_corner("B")?,
        Kind::Blue => mark_big("B", BLUE_MARK)?,
        Kind::Plain(Some(c)) if value.is_none() => mark_big(&c.to_string(), BLACK)?,
        Kind::Plain(_) => {}
    }
    if let Some(v) = value {
        root.draw(&Text::new(
            cell_text(v),
            // Low in the cell: the demonstrations pass through its centre.
            (x0 + cell / 2, y0 + cell - cell / 5),
            text_style((cell as f64 * 0.27).max(6.0), on_fill, HPos::Center, VPos::Center),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// The demonstrations as polylines through the cell centres, each on a dark underlay,
/// with a dot at the start and a legend below the grid.
fn draw_demos(
    root: &Area<'_>,
    grid: &Grid,
    demos: &[Trajectory],
    (left, top): (i32, i32),
    cell: i32,
) -> Result<(), String> {
    let n = demos.len();
    let spread = (cell / 10).max(1) as f64;
    for (l, tau) in demos.iter().enumerate() {
        let colour = PATH_COLOURS[l % PATH_COLOURS.len()];
        let off = ((l as f64 - (n as f64 - 1.0) / 2.0) * spread).round() as i32;
        let pts: Vec<(i32, i32)> = tau
            .states
            .iter()
            .filter(|s| s.idx() < grid.n_states())
            .map(|s| {
                let (r, c) = grid.row_col(s.idx());
                (
                    left + (c as i32 - 1) * cell + cell / 2 + off,
                    top + (r as i32 - 1) * cell + cell / 2 + off,
                )
            })
            .collect();
        if pts.is_empty() {
            continue;
        }
        root.draw(&PathElement::new(pts.clone(), BLACK.mix(0.45).stroke_width(4))).map_err(err)?;
        root.draw(&PathElement::new(pts.clone(), colour.stroke_width(2))).map_err(err)?;
        root.draw(&Circle::new(pts[0], 3, colour.filled())).map_err(err)?;
        // Legend entry.
        let y = top + grid.n_rows() as i32 * cell + 20;
        let x = left + l as i32 * 70;
        root.draw(&PathElement::new(vec![(x, y), (x + 22, y)], BLACK.mix(0.45).stroke_width(4)))
            .map_err(err)?;
        root.draw(&PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(2)))
            .map_err(err)?;
        root.draw(&Text::new(
            tau.name.clone(),
            (x + 26, y),
            text_style(11.0, BLACK, HPos::Left, VPos::Center),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// Number of slices of the colour bar.
pub const COLOUR_BAR_SLICES: usize = 64;

/// Width in pixels of the colour bar.
const BAR_W: i32 = 18;

/// A vertical viridis colour bar from 0 (bottom) to 1 (top) with ticks at quarters.
fn draw_colour_bar(root: &Area<'_>, (x, y): (i32, i32), h: i32) -> Result<(), String> {
    let n = COLOUR_BAR_SLICES as i32;
    for i in 0..n {
        let (ya, yb) = (y + h - (i + 1) * h / n, y + h - i * h / n);
        let v = (i as f64 + 0.5) / n as f64;
        root.draw(&Rectangle::new([(x, ya), (x + BAR_W, yb)], viridis(v).filled())).map_err(err)?;
    }
    root.draw(&Rectangle::new([(x, y), (x + BAR_W, y + h)], BLACK.stroke_width(1))).map_err(err)?;
    for q in 0..=4 {
        let ty = y + h - q * h / 4;
        root.draw(&PathElement::new(vec![(x + BAR_W, ty), (x + BAR_W + 4, ty)], BLACK))
            .map_err(err)?;
        root.draw(&Text::new(
            format!("{:.2}", q as f64 / 4.0),
            (x + BAR_W + 7, ty),
            text_style(11.0, BLACK, HPos::Left, VPos::Center),
        ))
        .map_err(err)?;
    }
    root.draw(&Text::new(
        "P(φ)".to_string(),
        (x + BAR_W / 2, y - 10),
        text_style(12.0, BLACK, HPos::Center, VPos::Center),
    ))
    .map_err(err)
}

/// One DFA layer of a learned policy on a grid: for every cell, ȳ of the product state
/// (cell, q) and the policy's most likely move there (`None` where the layer has no such
/// product state, or the state has no moves).
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyLayer {
    /// What the layer is (the DFA state and its obligation).
    pub title: String,
    /// ȳ per cell, row-major.
    pub y_bar: Vec<Option<f64>>,
    /// The most likely move per cell: its index in [`mdp::GRID_ACTIONS`] order (up,
    /// right, down, left) and its probability.
    pub best: Vec<Option<(usize, f64)>>,
}

/// The layers of the policy `pi` (one probability per row of `learner`'s learning MDP):
/// one per DFA state of the judging product that is neither accepting nor the trap, in
/// DFA order, with ȳ under `pi` (`learner.satisfaction`) and the most likely move.
pub fn policy_layers(
    learner: &irl::Learner<'_>,
    pi: &[f64],
    opts: &irl::FitOptions,
    grid: &Grid,
) -> Result<Vec<PolicyLayer>, irl::IrlError> {
    let (y_bar, _) = learner.satisfaction(pi, opts)?;
    let ep = learner.eval_product();
    let lifted = learner.lift_policy(pi);
    let m = ep.mdp();
    let dfa = ep.dfa();
    let mut layers = Vec::new();
    for q in 0..dfa.n_states() {
        let q = ltl::DfaState(q as u32);
        if dfa.is_accepting(q) || dfa.is_trap(q) {
            continue;
        }
        let mut y = vec![None; grid.n_states()];
        let mut best = vec![None; grid.n_states()];
        let mut any = false;
        for i in (0..ep.n_states()).filter(|&i| ep.origin(i).1 == q) {
            let cell = learner.base_state(i);
            if cell >= grid.n_states() {
                continue;
            }
            any = true;
            y[cell] = Some(y_bar[i]);
            best[cell] = m
                .rows(i)
                .max_by(|&a, &b| lifted[a].total_cmp(&lifted[b]))
                .map(|r| (m.row_action(r).idx(), lifted[r]));
        }
        if any {
            let mut name: String = dfa.state_name(q).chars().take(70).collect();
            if name.len() < dfa.state_name(q).len() {
                name.push('…');
            }
            layers.push(PolicyLayer { title: format!("q{}: {name}", q.0), y_bar: y, best });
        }
    }
    Ok(layers)
}

/// The learned policy per DFA layer ([`policy_layers`]), two panels a row: each cell
/// coloured by ȳ (viridis, value printed low in the cell on grids up to 12×12), with an
/// arrow for the most likely move whose opacity is its probability; the map's marks as
/// in [`task_svg`]. Cells outside a layer keep the map's colours.
pub fn policy_svg(grid: &Grid, layers: &[PolicyLayer], title: &str) -> String {
    let (n_rows, n_cols) = (grid.n_rows(), grid.n_cols());
    let small = n_rows <= 12 && n_cols <= 12;
    let cell: i32 = if small { 40 } else { (400 / n_rows.max(n_cols).max(1) as i32).max(4) };
    let (gw, gh) = (cell * n_cols as i32, cell * n_rows as i32);
    let (pad, head) = (24, 40);
    let per_row = layers.len().clamp(1, 2);
    let n_panel_rows = layers.len().div_ceil(2).max(1);
    let (pw, ph) = (gw + 2 * pad, gh + head + pad);
    let size = ((per_row as i32 * pw + 96) as u32, (40 + n_panel_rows as i32 * ph) as u32);
    with_svg(size, |root| {
        root.draw(&Text::new(
            title.to_string(),
            (pad, 10),
            text_style(16.0, BLACK, HPos::Left, VPos::Top),
        ))
        .map_err(err)?;
        for (k, layer) in layers.iter().enumerate() {
            let left = pad + (k % 2) as i32 * pw;
            let top = 40 + (k / 2) as i32 * ph + head;
            root.draw(&Text::new(
                layer.title.clone(),
                (left, top - 22),
                text_style(12.0, BLACK, HPos::Left, VPos::Top),
            ))
            .map_err(err)?;
            for text_pass in [false, true] {
                for s in 0..grid.n_states() {
                    let (r, c) = grid.row_col(s);
                    let (x0, y0) = (left + (c as i32 - 1) * cell, top + (r as i32 - 1) * cell);
                    let v = layer.y_bar.get(s).copied().flatten();
                    draw_cell(root, grid, s, (x0, y0), cell, v, small, text_pass)?;
                    if !text_pass && let Some(Some((a, p))) = layer.best.get(s) {
                        let dark = v.is_some_and(|v| v.is_nan() || v < 0.55);
                        draw_arrow(root, (x0, y0), cell, *a, *p, if dark { WHITE } else { BLACK })?;
                    }
                }
            }
            root.draw(&Rectangle::new([(left, top), (left + gw, top + gh)], BLACK.stroke_width(1)))
                .map_err(err)?;
        }
        draw_colour_bar(root, (per_row as i32 * pw + 8, 40 + head), gh)?;
        Ok(())
    })
}

/// An arrow from a cell's centre in the direction of move `a` (up, right, down, left),
/// opacity `p`, a little above the centre so the printed value stays readable.
fn draw_arrow(
    root: &Area<'_>,
    (x0, y0): (i32, i32),
    cell: i32,
    a: usize,
    p: f64,
    colour: RGBColor,
) -> Result<(), String> {
    let (cx, cy) = (x0 + cell / 2, y0 + cell * 2 / 5);
    let len = cell * 3 / 10;
    let (dx, dy) = match a {
        0 => (0, -1),
        1 => (1, 0),
        2 => (0, 1),
        _ => (-1, 0),
    };
    let tip = (cx + dx * len, cy + dy * len);
    let tail = (cx - dx * len, cy - dy * len);
    let head = (cell / 7).max(2);
    let style = colour.mix(p.clamp(0.05, 1.0)).stroke_width(2);
    root.draw(&PathElement::new(vec![tail, tip], style)).map_err(err)?;
    let (bx, by) = (tip.0 - dx * head, tip.1 - dy * head);
    let wing1 = (bx + dy * head, by + dx * head);
    let wing2 = (bx - dy * head, by - dx * head);
    root.draw(&Polygon::new(vec![tip, wing1, wing2], colour.mix(p.clamp(0.05, 1.0)).filled()))
        .map_err(err)
}

/// One μ of the Figure 5 sweep: the values of each run (NaN for a run that failed).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPoint {
    /// μ ≥ 0.
    pub mu: f64,
    /// Minimum of ȳ over S_I, one per run.
    pub min: Vec<f64>,
    /// Mean of ȳ over S_I, one per run.
    pub mean: Vec<f64>,
    /// J_mle at the learned θ, one per run.
    pub j_mle: Vec<f64>,
}

/// The x coordinate of μ: log10 μ, with μ = 0 drawn at `x_zero` (the left edge).
fn mu_x(mu: f64, x_zero: f64) -> f64 {
    if mu > 0.0 { mu.log10() } else { x_zero }
}

/// (min, mean, max) of the finite values, if any.
fn spread(v: &[f64]) -> Option<(f64, f64, f64)> {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.is_empty() {
        return None;
    }
    let lo = f.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let hi = f.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    Some((lo, f.iter().sum::<f64>() / f.len() as f64, hi))
}

/// Figure 5: (left) the minimum and the mean of ȳ over S_I against μ, (right) J_mle
/// against μ. x is log10 μ; μ = 0 sits at the left edge, one decade below the smallest
/// positive μ, and is labelled `0`. Each series is the mean over the runs (line), each
/// run a point, and the runs' min–max range a shaded band.
pub fn line_plot_svg(points: &[SweepPoint], title: &str) -> String {
    let positive = points.iter().filter(|p| p.mu > 0.0).map(|p| p.mu.log10());
    let lo = positive.clone().fold(f64::INFINITY, f64::min);
    let hi = positive.fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) =
        if lo.is_finite() { (lo.floor(), hi.ceil().max(lo.floor() + 1.0)) } else { (-1.0, 1.0) };
    let x_zero = lo - 1.0;
    let x_range = (x_zero - 0.2)..(hi + 0.2);
    let mut pts: Vec<&SweepPoint> = points.iter().collect();
    pts.sort_by(|a, b| a.mu.total_cmp(&b.mu));
    with_svg((1000, 440), |root| {
        let (title_area, body) = root.split_vertically(34);
        title_area
            .draw(&Text::new(
                title.to_string(),
                (12, 8),
                text_style(16.0, BLACK, HPos::Left, VPos::Top),
            ))
            .map_err(err)?;
        let (left, right) = body.split_horizontally(500);
        let fmt = move |x: &f64| {
            if (x - x_zero).abs() < 1e-6 {
                "0".to_string()
            } else if (x - x.round()).abs() < 1e-6 {
                format!("1e{}", x.round() as i64)
            } else {
                String::new()
            }
        };
        let n_labels = (x_range.end - x_range.start).ceil() as usize + 1;
        // Left: satisfaction.
        let mut chart = ChartBuilder::on(&left)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .caption("satisfaction of φ over S_I", ("sans-serif", 14))
            .build_cartesian_2d(x_range.clone(), 0.0..1.02)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_labels(n_labels)
            .x_label_formatter(&fmt)
            .x_desc("μ (log scale; μ = 0 at the left edge)")
            .y_desc("ȳ")
            .draw()
            .map_err(err)?;
        let series: [(&str, RGBColor, Getter); 2] = [
            ("min over S_I", RGBColor(214, 39, 40), |p| &p.min),
            ("mean over S_I", RGBColor(31, 119, 180), |p| &p.mean),
        ];
        for (name, colour, get) in series {
            draw_series(&mut chart, &pts, x_zero, colour, get, name)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        // Right: J_mle.
        let all: Vec<f64> =
            pts.iter().flat_map(|p| p.j_mle.iter().copied()).filter(|v| v.is_finite()).collect();
        let (ylo, yhi) = match spread(&all) {
            Some((a, _, b)) if b > a => (a - 0.05 * (b - a), b + 0.05 * (b - a)),
            Some((a, _, _)) => (a - 1.0, a + 1.0),
            None => (0.0, 1.0),
        };
        let mut chart = ChartBuilder::on(&right)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .caption("J_mle at the learned θ", ("sans-serif", 14))
            .build_cartesian_2d(x_range.clone(), ylo..yhi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_labels(n_labels)
            .x_label_formatter(&fmt)
            .x_desc("μ (log scale; μ = 0 at the left edge)")
            .y_desc("J_mle")
            .draw()
            .map_err(err)?;
        draw_series(&mut chart, &pts, x_zero, RGBColor(44, 160, 44), |p| &p.j_mle, "J_mle")?;
        Ok(())
    })
}

/// Picks one series out of a sweep point.
type Getter = fn(&SweepPoint) -> &[f64];

type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A band (min–max over runs), a line (mean over runs) and one point per run.
fn draw_series(
    chart: &mut Chart<'_, '_>,
    pts: &[&SweepPoint],
    x_zero: f64,
    colour: RGBColor,
    get: Getter,
    name: &str,
) -> Result<(), String> {
    let stats: Vec<(f64, (f64, f64, f64))> =
        pts.iter().filter_map(|p| spread(get(p)).map(|s| (mu_x(p.mu, x_zero), s))).collect();
    if stats.is_empty() {
        return Ok(());
    }
    let mut band: Vec<(f64, f64)> = stats.iter().map(|(x, s)| (*x, s.2)).collect();
    band.extend(stats.iter().rev().map(|(x, s)| (*x, s.0)));
    chart.draw_series(std::iter::once(Polygon::new(band, colour.mix(0.18)))).map_err(err)?;
    chart
        .draw_series(LineSeries::new(stats.iter().map(|(x, s)| (*x, s.1)), colour.stroke_width(2)))
        .map_err(err)?
        .label(name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
    let runs = pts.iter().flat_map(|p| {
        let x = mu_x(p.mu, x_zero);
        get(p).iter().filter(|v| v.is_finite()).map(move |&v| (x, v))
    });
    chart
        .draw_series(runs.map(|(x, v)| Circle::new((x, v), 3, colour.stroke_width(1))))
        .map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn grid() -> Grid {
        let legend: BTreeMap<char, Vec<String>> = [
            ('B', vec!["b".to_string()]),
            ('Y', vec!["y".to_string()]),
            ('R', vec!["r".to_string()]),
            ('1', vec!["g1".to_string()]),
            ('.', vec!["w".to_string()]),
        ]
        .into_iter()
        .collect();
        Grid::parse("BY.\n.R.\n..1\n", legend, vec!["y".into()], 0.0).unwrap()
    }

    fn demos(g: &Grid) -> Vec<Trajectory> {
        let path = |name: &str, cells: &[(usize, usize)], actions: &[u32]| Trajectory {
            name: name.into(),
            states: cells.iter().map(|&(r, c)| mdp::StateId(g.state_idx(r, c) as u32)).collect(),
            actions: actions.iter().map(|&a| mdp::ActionId(a)).collect(),
        };
        vec![
            path("d1", &[(1, 1), (2, 1), (3, 1), (3, 2), (3, 3)], &[2, 2, 1, 1]),
            path("d2", &[(1, 1), (2, 1), (3, 1)], &[2, 2]),
        ]
    }

    /// Checks that every opened tag is closed in order; returns the tag names seen.
    fn balanced_tags(svg: &str) -> Result<Vec<String>, String> {
        let mut stack: Vec<String> = Vec::new();
        let mut seen = Vec::new();
        let mut rest = svg;
        while let Some(i) = rest.find('<') {
            rest = &rest[i + 1..];
            let j = rest.find('>').ok_or("unterminated tag")?;
            let tag = &rest[..j];
            rest = &rest[j + 1..];
            if let Some(name) = tag.strip_prefix('/') {
                let top = stack.pop().ok_or(format!("</{name}> without an opening tag"))?;
                if top != name.trim() {
                    return Err(format!("<{top}> closed by </{name}>"));
                }
            } else {
                let name = tag.split_whitespace().next().unwrap_or("").trim_end_matches('/');
                seen.push(name.to_string());
                if !tag.ends_with('/') {
                    stack.push(name.to_string());
                }
            }
        }
        if stack.is_empty() { Ok(seen) } else { Err(format!("unclosed tags {stack:?}")) }
    }

    /// Rect elements of the given width and height that are filled.
    fn filled_rects(svg: &str, w: i32, h: i32) -> usize {
        let key = format!("width=\"{w}\" height=\"{h}\"");
        svg.lines()
            .filter(|l| l.starts_with("<rect") && l.contains(&key) && !l.contains("fill=\"none\""))
            .count()
    }

    #[test]
    fn heatmap_is_balanced_svg_with_one_rect_per_cell_a_colour_bar_and_the_paths() {
        let g = grid();
        let d = demos(&g);
        let values: Vec<Option<f64>> =
            (0..9).map(|s| if s == 1 || s == 4 { None } else { Some(s as f64 / 10.0) }).collect();
        let svg = task_svg(&g, &d, Some(&values), "test <&> title");
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        let tags = balanced_tags(&svg).unwrap();
        assert_eq!(tags.iter().filter(|t| *t == "svg").count(), 1);
        assert_eq!(filled_rects(&svg, 44, 44), 9);
        // The colour bar: its slices and its label.
        let slices = svg
            .lines()
            .filter(|l| {
                l.starts_with("<rect") && l.contains("width=\"18\"") && !l.contains("fill=\"none\"")
            })
            .count();
        assert_eq!(slices, COLOUR_BAR_SLICES);
        assert!(svg.contains("P(φ)"));
        // One polyline per demonstration in its own colour (plus a dark underlay).
        for colour in ["#FFFFFF", "#FF7F0E"] {
            let n = svg
                .lines()
                .filter(|l| {
                    l.starts_with("<polyline") && l.contains(&format!("stroke=\"{colour}\""))
                })
                .count();
            assert!(n >= 1, "no polyline in {colour}");
        }
        // The five cell centres of d1 (x = 34 + 44·(c − 1) + 22), offset by −cell/10/2.
        assert!(svg.contains("points=\"54,72 54,116 54,160 98,160 142,160 \""), "{svg}");
        // Values printed, marks drawn, the title escaped.
        assert!(svg.contains("\n0.30\n</text>"));
        assert!(svg.contains("\nR\n") && svg.contains("\nY\n") && svg.contains("\nB\n"));
        assert!(svg.contains("test &lt;&amp;&gt; title"));
    }

    #[test]
    fn map_without_values_has_no_colour_bar_and_marks_every_kind() {
        let g = grid();
        let svg = task_svg(&g, &demos(&g), None, "map");
        balanced_tags(&svg).unwrap();
        assert_eq!(filled_rects(&svg, 44, 44), 9);
        assert!(!svg.contains("P(φ)"));
        for mark in ["\nB\n", "\nY\n", "\nR\n", "\n1\n", "d1", "d2"] {
            assert!(svg.contains(mark), "missing {mark:?}");
        }
    }

    #[test]
    fn large_grids_print_no_values_and_wrong_length_values_are_ignored() {
        let legend: BTreeMap<char, Vec<String>> =
            [('.', vec!["w".to_string()])].into_iter().collect();
        let map = vec![".".repeat(20); 20].join("\n");
        let g = Grid::parse(&map, legend, vec![], 0.0).unwrap();
        let values = vec![Some(0.33); 400];
        let svg = task_svg(&g, &[], Some(&values), "big");
        balanced_tags(&svg).unwrap();
        assert_eq!(filled_rects(&svg, 28, 28), 400);
        assert!(!svg.contains("0.33"));
        let svg = task_svg(&g, &[], Some(&values[..3]), "bad");
        assert!(!svg.contains("P(φ)"));
    }

    #[test]
    fn sweep_plot_has_two_panels_a_zero_label_bands_and_points() {
        let pts: Vec<SweepPoint> = [0.0, 1e-4, 1e-2, 1.0, 10.0]
            .iter()
            .map(|&mu| SweepPoint {
                mu,
                min: vec![0.1 + mu / 20.0, 0.2, f64::NAN],
                mean: vec![0.8, 0.9, 0.85],
                j_mle: vec![40.0 + mu, 41.0, 42.0],
            })
            .collect();
        let svg = line_plot_svg(&pts, "Figure 5");
        assert!(svg.starts_with("<svg"));
        balanced_tags(&svg).unwrap();
        assert!(
            svg.contains("satisfaction of φ over S_I") && svg.contains("J_mle at the learned θ")
        );
        assert!(svg.contains("\n0\n</text>"), "no `0` label at the left edge");
        assert!(svg.contains("1e-4") && svg.contains("1e1"));
        assert_eq!(svg.matches("<polygon").count(), 3, "one band per series");
        assert_eq!(svg.matches("<circle").count(), 5 * 2 + 5 * 3 + 5 * 3);
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
    }
}
