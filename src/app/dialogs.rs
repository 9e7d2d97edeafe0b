//! File dialogs that always answer and never hold the UI thread: the system dialog
//! (rfd) on its own thread, exolink's own browser ([`super::file_browser`]) where no
//! system dialog answers or the user prefers it, or (in tests) a scripted queue. What
//! the chosen path is for travels with the request ([`FilePurpose`]) and is carried
//! out when the answer comes ([`ExolinkApp::on_file`]).

use super::ExolinkApp;
use super::file_browser::{BrowseKind, Browsed, FileBrowser};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::{Duration, Instant};

/// File dialogs: the system's, exolink's own, or scripted for tests.
#[derive(Clone, Debug, Default)]
pub enum Dialogs {
    /// The platform's dialogs (rfd, on a thread of their own); exolink's own browser
    /// where none answers.
    #[default]
    Native,
    /// exolink's own browser always.
    InApp,
    /// Each dialog returns the next path of the queue at once (an empty queue is a
    /// cancelled dialog).
    Scripted(Arc<std::sync::Mutex<std::collections::VecDeque<PathBuf>>>),
}

/// What a chosen path is for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilePurpose {
    /// File → Open.
    OpenStudy,
    /// File → Save as.
    SaveStudy,
    /// File → Import gait.
    ImportGait,
    /// File → Import gait with options: the file, then the import window.
    ImportGaitOptions,
    /// The import window's force file.
    ImportGrf,
    /// Gait set → Add gaits.
    AddGaits,
    /// File → Export.
    Export(super::panels::Export),
    /// Atlas screen → Choose folder.
    ScreenFolder,
}

/// One request for a path.
#[derive(Clone, Debug)]
pub struct FileRequest {
    /// What the path is for.
    pub purpose: FilePurpose,
    /// Open, save or folder.
    pub kind: BrowseKind,
    /// The dialog's title.
    pub title: String,
    /// The suggested file name (saving).
    pub name: String,
    /// File kinds: label and extensions.
    pub filters: Vec<(String, Vec<String>)>,
}

/// A system dialog that answers "nothing" sooner than this did not show itself (no
/// portal, no zenity): no one cancels a dialog this fast.
const NO_DIALOG_WITHIN: Duration = Duration::from_millis(400);

/// A dialog under way.
pub enum OpenDialog {
    /// The system dialog on its thread, asked at `since`.
    System {
        /// The request.
        request: FileRequest,
        /// When it was asked.
        since: Instant,
        /// Its answer.
        answer: Receiver<Option<PathBuf>>,
    },
    /// exolink's own browser.
    Browser {
        /// The request.
        request: FileRequest,
        /// The browser.
        browser: FileBrowser,
    },
}

/// The system dialog for `r` on a thread named `file dialog`; `None` when the thread
/// cannot start.
fn system_dialog(r: &FileRequest) -> Option<Receiver<Option<PathBuf>>> {
    let (tx, rx) = std::sync::mpsc::channel();
    let r = r.clone();
    std::thread::Builder::new()
        .name("file dialog".into())
        .spawn(move || {
            let mut d = rfd::FileDialog::new().set_title(&r.title);
            for (label, ext) in &r.filters {
                let ext: Vec<&str> = ext.iter().map(String::as_str).collect();
                d = d.add_filter(label, &ext);
            }
            let answer = match r.kind {
                BrowseKind::Open => d.pick_file(),
                BrowseKind::Save => d.set_file_name(&r.name).save_file(),
                BrowseKind::Folder => d.pick_folder(),
            };
            let _ = tx.send(answer);
        })
        .ok()?;
    Some(rx)
}

impl ExolinkApp {
    /// Asks for a path for `purpose` (one dialog at a time; a second request while
    /// one is open is ignored): at once with scripted dialogs, else when the dialog
    /// answers, in a later frame.
    pub(super) fn ask_file(&mut self, purpose: FilePurpose, kind: BrowseKind, name: &str, filters: &[(&str, &[&str])]) {
        if self.session.dialog.is_some() {
            return;
        }
        let request = FileRequest {
            purpose,
            kind,
            title: dialog_title(purpose).to_string(),
            name: name.to_string(),
            filters: filters
                .iter()
                .map(|(l, e)| (l.to_string(), e.iter().map(|x| x.to_string()).collect()))
                .collect(),
        };
        match &self.session.dialogs {
            Dialogs::Scripted(q) => {
                let next = q.lock().ok().and_then(|mut q| q.pop_front());
                match next {
                    Some(p) => self.on_file(purpose, &p),
                    None => self.session.after_save = None,
                }
            }
            Dialogs::InApp => self.open_browser(request),
            Dialogs::Native => match system_dialog(&request) {
                Some(answer) => {
                    self.session.dialog = Some(OpenDialog::System {
                        request,
                        since: Instant::now(),
                        answer,
                    });
                }
                None => self.open_browser(request),
            },
        }
    }

    /// Opens exolink's own browser for `request`, in the study's folder (else the
    /// working folder).
    fn open_browser(&mut self, request: FileRequest) {
        let dir = self
            .session
            .path
            .as_deref()
            .and_then(Path::parent)
            .map(Path::to_path_buf)
            .or_else(|| std::env::current_dir().ok())
            .unwrap_or_default();
        let filters: Vec<(&str, Vec<&str>)> = request
            .filters
            .iter()
            .map(|(l, e)| (l.as_str(), e.iter().map(String::as_str).collect()))
            .collect();
        let borrowed: Vec<(&str, &[&str])> = filters.iter().map(|(l, e)| (*l, e.as_slice())).collect();
        let browser = FileBrowser::new(&request.title, request.kind, &dir, &request.name, &borrowed);
        self.session.dialog = Some(OpenDialog::Browser { request, browser });
    }

    /// The dialog under way, for one frame: its answer carried out when it comes; a
    /// system dialog that answered nothing at once replaced by exolink's own browser
    /// (for the rest of the session), saying so.
    pub(super) fn dialog_frame(&mut self, ctx: &egui::Context) {
        let Some(dialog) = self.session.dialog.take() else {
            return;
        };
        match dialog {
            OpenDialog::System { request, since, answer } => match answer.try_recv() {
                Ok(Some(p)) => self.on_file(request.purpose, &p),
                Ok(None) if since.elapsed() >= NO_DIALOG_WITHIN => self.session.after_save = None,
                Ok(None) | Err(TryRecvError::Disconnected) => {
                    self.session.dialogs = Dialogs::InApp;
                    self.toast(
                        "No system file dialog answered (no xdg-desktop-portal or zenity here?): using exolink's own file browser",
                    );
                    self.open_browser(request);
                }
                Err(TryRecvError::Empty) => {
                    ctx.request_repaint_after(Duration::from_millis(100));
                    self.session.dialog = Some(OpenDialog::System { request, since, answer });
                }
            },
            OpenDialog::Browser { request, mut browser } => match browser.show(ctx) {
                Browsed::Chosen(p) => self.on_file(request.purpose, &p),
                Browsed::Cancelled => self.session.after_save = None,
                Browsed::Open => self.session.dialog = Some(OpenDialog::Browser { request, browser }),
            },
        }
    }

    /// File → File dialogs: the system's or exolink's own (scripted ones, in tests,
    /// stay as they are).
    pub(super) fn dialogs_menu(&mut self, ui: &mut egui::Ui) {
        if matches!(self.session.dialogs, Dialogs::Scripted(_)) {
            return;
        }
        let mut own = matches!(self.session.dialogs, Dialogs::InApp);
        if ui
            .checkbox(&mut own, "exolink's own file dialogs")
            .on_hover_text("Instead of the system's (which need an xdg-desktop-portal or zenity on Linux)")
            .changed()
        {
            self.session.dialogs = if own { Dialogs::InApp } else { Dialogs::Native };
        }
    }

    /// Whether a file dialog is open (the app then takes no other).
    pub fn dialog_open(&self) -> bool {
        self.session.dialog.is_some()
    }

    /// Carries out what a chosen path `p` was asked for.
    pub(super) fn on_file(&mut self, purpose: FilePurpose, p: &Path) {
        match purpose {
            FilePurpose::OpenStudy => {
                self.open_path(p);
            }
            FilePurpose::SaveStudy => {
                let saved = self.save_to(p);
                if let Some(what) = self.session.after_save.take()
                    && saved
                {
                    self.session.close_now = what == super::Pending::Quit;
                    self.carry_out(what);
                }
            }
            FilePurpose::ImportGait => {
                self.import_gait(p);
            }
            FilePurpose::ImportGaitOptions => self.open_import_choices(p, None),
            FilePurpose::ImportGrf => self.set_import_grf(p),
            FilePurpose::AddGaits => self.add_gaits_from(p),
            FilePurpose::Export(what) => self.export_in_background(what, p),
            FilePurpose::ScreenFolder => self.open_screen(p.to_path_buf()),
        }
    }
}

/// The title of the dialog for `purpose`.
fn dialog_title(purpose: FilePurpose) -> &'static str {
    match purpose {
        FilePurpose::OpenStudy => "Open a study",
        FilePurpose::SaveStudy => "Save the study as",
        FilePurpose::ImportGait | FilePurpose::ImportGaitOptions => "Import a gait",
        FilePurpose::ImportGrf => "Choose the ground reactions (force plates)",
        FilePurpose::AddGaits => "Add gaits to the set",
        FilePurpose::Export(_) => "Export",
        FilePurpose::ScreenFolder => "Choose the screen's folder",
    }
}
