//! The type picker's Atlas tab: every six- and eight-link leg of the atlas, filtered by
//! links, group class and solvability; opening a solvable leg finds dimensions that
//! assemble off the UI thread and replaces the design as one undo step.

use super::ExolinkApp;
use super::jobs::Task;
use super::sketch::{Sketch, draw_thumb};
use crate::linkage::design::Design;
use crate::linkage::groups::assur::assur_kinds;
use crate::structure::atlas::describe::{LegId, leg, type_map};
use crate::structure::atlas::{GroupClass, assignments};
use crate::study::Command;

/// One leg in the list.
#[derive(Clone, Debug)]
pub struct AtlasRow {
    /// Its id.
    pub id: LegId,
    /// The groups beyond dyads it needs, in words.
    pub needs: String,
    /// The largest group class it needs.
    pub largest: Option<GroupClass>,
    /// True when exolink solves every group it needs.
    pub solvable: bool,
    /// exolink's leg type names for it, if any.
    pub types: String,
}

/// Which legs a list shows by the Assur groups they need: one choice per kind the
/// `linkage::groups` list registers, so a new kind appears in the Atlas and Screen tabs
/// with no change here.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ClassFilter {
    /// Every leg.
    #[default]
    All,
    /// Dyads alone.
    Dyads,
    /// The registered kind at this index of `assur_kinds()` (not the dyad).
    Kind(usize),
    /// Groups no registered kind solves.
    Larger,
}

impl ClassFilter {
    /// Every filter with its label; `larger` adds the unsolvable groups' filter.
    pub(super) fn choices(larger: bool) -> Vec<(ClassFilter, String)> {
        let mut out = vec![
            (ClassFilter::All, "all groups".to_string()),
            (ClassFilter::Dyads, "dyads only".to_string()),
        ];
        for (i, k) in assur_kinds().iter().enumerate() {
            if k.links != 2 {
                out.push((ClassFilter::Kind(i), format!("with {}", k.called)));
            }
        }
        if larger {
            out.push((ClassFilter::Larger, "with larger groups".to_string()));
        }
        out
    }

    /// True when a leg whose largest group is `c` is shown.
    fn keeps(self, c: Option<GroupClass>) -> bool {
        match (self, c) {
            (ClassFilter::All, _) => true,
            (_, None) => false,
            (ClassFilter::Dyads, Some(c)) => c.is_dyad(),
            (ClassFilter::Kind(i), Some(c)) => matches!(c, GroupClass::Solved { kind, .. } if kind == i),
            (ClassFilter::Larger, Some(c)) => !c.solvable(),
        }
    }

    /// True when a screened leg that needs `groups` (class names in solve order) is
    /// shown: it holds a group of the chosen kind.
    pub(super) fn keeps_screened(self, groups: &[String]) -> bool {
        let kind = |name: &str| assur_kinds().iter().find(|k| k.names(name));
        match self {
            ClassFilter::All => true,
            ClassFilter::Dyads => groups.iter().all(|g| kind(g).is_some_and(|k| k.links == 2)),
            ClassFilter::Kind(i) => assur_kinds().get(i).is_some_and(|k| groups.iter().any(|g| k.names(g))),
            ClassFilter::Larger => groups.iter().any(|g| kind(g).is_none()),
        }
    }
}

/// The Atlas tab's state.
pub struct AtlasBrowser {
    /// Links per chain shown (6 or 8).
    pub links: usize,
    /// Group filter.
    pub class: ClassFilter,
    /// Only legs exolink solves.
    pub solvable_only: bool,
    rows: Option<Task<Vec<AtlasRow>>>,
    pending: Option<(LegId, Task<Design>)>,
    /// Thumbnails drawn on hover, one at a time off the UI thread.
    sketches: std::collections::HashMap<LegId, Task<Option<Sketch>>>,
}

impl Default for AtlasBrowser {
    fn default() -> Self {
        AtlasBrowser {
            links: 8,
            class: ClassFilter::All,
            solvable_only: true,
            rows: None,
            pending: None,
            sketches: std::collections::HashMap::new(),
        }
    }
}

/// Every six- and eight-link leg with its needs and type names (off the UI thread).
fn rows() -> Result<Vec<AtlasRow>, String> {
    let types = type_map();
    let mut out = Vec::new();
    for links in [6, 8] {
        for (index, a) in assignments(links).map_err(|e| e.to_string())?.iter().enumerate() {
            let id = LegId { links, index };
            out.push(AtlasRow {
                id,
                needs: a.needs(),
                largest: a.largest(),
                solvable: a.solvable(),
                types: types.get(&id).map(|t| t.join(", ")).unwrap_or_default(),
            });
        }
    }
    Ok(out)
}

/// The leg drawn with schematic dimensions, if its type compiles and some are found.
fn leg_sketch(id: LegId) -> Option<Sketch> {
    let (g, a) = leg(id).ok()?;
    Sketch::of(&crate::structure::atlas::compile::compile(&g, &a).ok()?)
}

/// The Open button's tooltip: what it does and the leg's drawing once computed.
fn leg_tooltip(ui: &mut egui::Ui, id: LegId, sketch: Option<&mut Task<Option<Sketch>>>) {
    ui.label(format!("A design of atlas leg {id} with dimensions that assemble"));
    match sketch.map(|t| t.poll()) {
        Some(Some(Ok(Some(s)))) => {
            let (rect, _) = ui.allocate_exact_size(egui::vec2(160.0, 120.0), egui::Sense::hover());
            draw_thumb(ui, rect, s, false);
        }
        Some(Some(_)) => {
            ui.label("(no drawing found)");
        }
        _ => {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label("drawing…");
            });
            ui.ctx().request_repaint_after(std::time::Duration::from_millis(100));
        }
    }
}

impl ExolinkApp {
    /// The Atlas tab of the type picker; returns true when a design was opened (the
    /// window then closes).
    pub(super) fn atlas_tab(&mut self, ui: &mut egui::Ui) -> bool {
        let b = &mut self.panels.atlas;
        ui.horizontal(|ui| {
            ui.label("Links");
            for n in [6, 8] {
                ui.selectable_value(&mut b.links, n, n.to_string());
            }
            ui.checkbox(&mut b.solvable_only, "solvable only");
        });
        ui.horizontal_wrapped(|ui| {
            // Every six- and eight-link leg is solvable (the general solver takes the
            // six-link groups): no "larger groups" to filter for.
            for (c, name) in ClassFilter::choices(false) {
                ui.selectable_value(&mut b.class, c, name);
            }
        });
        let task = b.rows.get_or_insert_with(|| Task::spawn("atlas legs", |_, _| rows()));
        let Some(all) = task.ready_or_show(ui).cloned() else {
            return false;
        };
        let shown: Vec<&AtlasRow> = all
            .iter()
            .filter(|r| r.id.links == b.links && b.class.keeps(r.largest))
            .filter(|r| !b.solvable_only || r.solvable)
            .collect();
        ui.label(format!(
            "{} of the {} {}-link legs",
            shown.len(),
            all.iter().filter(|r| r.id.links == b.links).count(),
            b.links
        ));
        let busy = b.pending.is_some();
        let mut open = None;
        egui::ScrollArea::vertical().max_height(420.0).show(ui, |ui| {
            egui::Grid::new("atlas legs")
                .num_columns(4)
                .striped(true)
                .show(ui, |ui| {
                    for r in &shown {
                        ui.monospace(r.id.to_string());
                        ui.label(&r.needs);
                        ui.label(&r.types);
                        let solvable = r.solvable;
                        let button = ui.add_enabled(solvable && !busy, egui::Button::new("Open"));
                        let label = format!("Open atlas leg {}", r.id);
                        button.widget_info(|| {
                            egui::WidgetInfo::labeled(egui::Role::Button, solvable && !busy, label.clone())
                        });
                        let id = r.id;
                        if button.hovered() && solvable {
                            let drawing = b.sketches.values().any(|t| t.running());
                            if !drawing && !b.sketches.contains_key(&id) {
                                b.sketches
                                    .insert(id, Task::spawn("atlas thumbnail", move |_, _| Ok(leg_sketch(id))));
                            }
                        }
                        let sketch = b.sketches.get_mut(&id);
                        if button.on_hover_ui(|ui| leg_tooltip(ui, id, sketch)).clicked() {
                            open = Some(r.id);
                        }
                        ui.end_row();
                    }
                });
        });
        if let Some(id) = open {
            b.pending = Some((
                id,
                Task::spawn("atlas leg design", move |c, s| {
                    s(format!("atlas leg {id}: random poses, 8 seeds"));
                    crate::structure::atlas::describe::design(id, 1..=8, 2_500, c).map_err(|e| e.to_string())
                }),
            ));
        }
        self.atlas_pending(ui)
    }

    /// Shows the leg being opened and takes its design when it is ready.
    fn atlas_pending(&mut self, ui: &mut egui::Ui) -> bool {
        let Some((id, task)) = &mut self.panels.atlas.pending else {
            return false;
        };
        let id = *id;
        match task.poll() {
            None => {
                let status = task.status();
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label(if status.is_empty() {
                        format!("atlas leg {id}…")
                    } else {
                        status
                    });
                    if ui.button("Cancel").clicked() {
                        task.cancel();
                    }
                });
                ui.ctx().request_repaint_after(std::time::Duration::from_millis(100));
                false
            }
            Some(result) => {
                let result = result.clone();
                self.panels.atlas.pending = None;
                match result {
                    Ok(d) => {
                        let code = d.linkage.configuration_code();
                        self.edit(Command::ReplaceDesign(d), None);
                        self.framing.request_fit();
                        self.toast(format!("atlas leg {id} (configuration {code}): dimensions that assemble; run synthesis to fit the gait"));
                        true
                    }
                    Err(e) => {
                        self.toast_error(e);
                        false
                    }
                }
            }
        }
    }
}
