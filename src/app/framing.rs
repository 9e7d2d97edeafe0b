//! How the canvas frames the linkage it draws: fitted at start, on request (F,
//! double-click, View → Fit) and on a resize, and whenever the design drawn — the
//! study's, a synthesis's best so far, a co-design preview, a result applied or undone,
//! an atlas leg opened — sweeps outside the view, and a preview whenever it changes; a
//! view the user zoomed or panned is left where they put it until they ask for a fit.

use crate::geom::Vec2;
use crate::linkage::design::Design;
use crate::render::View;

/// Free border (px) around a fitted linkage.
const MARGIN_PX: f32 = 30.0;

/// The share of the canvas below which a design, in both directions, counts as shrunk
/// to a corner of its view (after an undo to a smaller design, say) and is refitted.
const SMALL_SHARE: f32 = 0.4;

/// The canvas's view and what it was fitted to.
#[derive(Default)]
pub(super) struct Framing {
    /// The view; `None` until the first fit.
    pub view: Option<View>,
    /// Fit at the next frame ([`Framing::request_fit`]).
    fit_requested: bool,
    /// Canvas size (points) at the last fit: a resized canvas refits the linkage unless
    /// the user placed the view.
    fitted: Option<[f32; 2]>,
    /// The user zoomed or panned since the last fit.
    pub moved: bool,
    /// The design last checked against the view (its type and values), so the check runs
    /// once per change, not every frame.
    checked: Option<(String, Vec<f64>)>,
}

impl Framing {
    /// A framing that fits at the first frame.
    pub fn new() -> Framing {
        Framing {
            fit_requested: true,
            ..Framing::default()
        }
    }

    /// Asks for a fit at the next frame.
    pub fn request_fit(&mut self) {
        self.fit_requested = true;
    }

    /// The view for this frame of a `size` canvas drawing `drawn` (a `preview` or the
    /// study's design): refitted where asked, resized, or where a changed design leaves
    /// the view (a changed preview always), unless the user has placed it; `fallback` is
    /// the box used where the design does not assemble.
    pub fn frame(&mut self, drawn: &Design, preview: bool, size: [f32; 2], fallback: Option<(Vec2, Vec2)>) -> View {
        let resized = self
            .fitted
            .is_some_and(|f| (f[0] - size[0]).abs() > 1.0 || (f[1] - size[1]).abs() > 1.0);
        // Compared in place: a copy of the key only when the design changed.
        let changed = self
            .checked
            .as_ref()
            .is_none_or(|(t, v)| *t != drawn.type_name || *v != drawn.values);
        let mut swept = None;
        if changed {
            swept = swept_box(drawn);
            self.checked = Some((drawn.type_name.clone(), drawn.values.clone()));
        }
        // A changed design that leaves the view, or shrinks to a corner of it.
        let misframed = match (&self.view, swept) {
            (Some(v), Some(b)) => misframed(v, b, size),
            _ => false,
        };
        // A preview (a search's best so far, a hovered front design) is fitted whenever it
        // changes: nothing is dragged on it, and its view is then that of the design shown,
        // not of whichever earlier one last left the view. The study's own design is
        // refitted only when it leaves the view, so a joint being dragged stays put.
        let follow = preview && changed;
        if self.fit_requested || self.view.is_none() || (!self.moved && (resized || misframed || follow)) {
            let b = swept
                .or_else(|| swept_box(drawn))
                .or(fallback)
                .unwrap_or((Vec2::new(-200.0, -400.0), Vec2::new(400.0, 100.0)));
            self.view = Some(View::fit(b.0, b.1, size, MARGIN_PX));
            self.fit_requested = false;
            self.fitted = Some(size);
            self.moved = false;
        }
        self.view.unwrap_or(View {
            center: Vec2::ZERO,
            scale: 1.0,
        })
    }
}

/// The box (mm) every joint of `design` sweeps over the cycle; `None` where it does not
/// assemble everywhere.
pub(super) fn swept_box(design: &Design) -> Option<(Vec2, Vec2)> {
    // The phases of the drawn traces, so the box is that of what is drawn.
    crate::render::scene::Traces::of(design, crate::render::scene::TRACE_SAMPLES)
        .ok()?
        .bounds()
}

/// True when the box `b` (mm) leaves a `size` canvas under `view` (a pixel of slack
/// aside), or spans less than [`SMALL_SHARE`] of it both across and up.
fn misframed(view: &View, (lo, hi): (Vec2, Vec2), size: [f32; 2]) -> bool {
    let (a, z) = (view.to_screen(lo, size), view.to_screen(hi, size));
    let on = |s: [f32; 2]| s[0] >= -1.0 && s[0] <= size[0] + 1.0 && s[1] >= -1.0 && s[1] <= size[1] + 1.0;
    let small = (z[0] - a[0]).abs() < SMALL_SHARE * size[0] && (a[1] - z[1]).abs() < SMALL_SHARE * size[1];
    !(on(a) && on(z)) || small
}
