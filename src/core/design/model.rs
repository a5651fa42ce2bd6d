//! Aircraft models and the model-file format (`assets/models/*.toml`).
//!
//! Two schemas are accepted:
//!
//! * **state-space** — `A`, `B`, `C` (optional `D`) given as arrays of rows (the paper's
//!   Table 1 is `assets/models/elastic_transport.toml`);
//! * **stability derivatives** — a `[derivatives]` table with the terms of the paper's
//!   Eq. 40 (states α, q, η₁, η̇₁), from which the state-space is assembled
//!   ([`Derivatives::state_space`]); the literal approximations of Eqs. 37–38 are computed
//!   from the same table ([`super::analytic::literal_dipole`]).
//!
//! A third form names a data file for its matrices, `matrices = "model.mat"` (MATLAB `.mat`
//! or NumPy `.npz`, relative to the TOML file): the file is read by the caller's loader
//! ([`Model::from_toml_str_with`]; the format readers live at the crate's edge,
//! `crate::interchange`, so this module stays bytes-free numerics) and the TOML adds the
//! names, units and `[paper]`/`[dipole]` tables. [`Model::from_matrices`] builds a model from
//! such matrices alone, with the paper's signal layout ([`PAPER_LAYOUT_NOTE`]) when B is n×2
//! and C is 3×n.
//!
//! All carry the signal names and roles: `feedback` (the measurements both control laws feed
//! back, e.g. `["q", "q_cockpit"]`) and `followed` (the outputs the model-following design
//! tracks, e.g. `["alpha", "q"]`). An optional `[paper]` table holds the paper's printed values,
//! shown beside the computed ones (display only). An optional `[dipole]` table ([`DipoleSpec`])
//! asks for the literal aeroelastic-dipole approximations of Eqs. 37–38: which zero is the
//! dipole's and whose derivatives to use. Every defect gives a [`ModelError`] naming the file,
//! the field and what is wrong.
//!
//! ## Input limits
//!
//! | what | limit | why |
//! | --- | --- | --- |
//! | file | a regular file of at most [`MAX_FILE_BYTES`] (64 MiB) of UTF-8 text | FIFOs, devices (`/dev/urandom`) and folders are refused before they are opened for reading, so nothing blocks or reads without end |
//! | entries of A, B, C, D and of `[derivatives]` | finite, \|x\| ≤ [`MAX_ENTRY_ABS`] (1e12), and 0 or \|x\| ≥ [`MIN_ENTRY_ABS`] (1e-100) | beyond 1e12 sums of products of entries lose every digit of the smaller terms and the balancing of the eigenvalue routines stops converging (one entry of 1.4e154 hung it); one non-zero entry of 1e-200 made the balancing scale the matrix out of range (σ_min 13 % off) |
//! | states | 1 to [`MAX_STATES`] (1000) | the dense kernels cost O(n³): ≈ 25·n³ flops for eigenvalues with vectors, ≈ 200·(2n)³ for a Riccati solve (≈ 1.6·10¹² at n = 1000, minutes on one core) |
//! | inputs, outputs | 1 to [`MAX_SIGNALS`] (64) each | the loops are square (inputs = feedback measurements) |
//!
//! Strings (names, units, descriptions) are stored as given; the command line escapes control
//! characters when it prints them.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::DMatrix;
use serde::Deserialize;

use crate::core::lti::statespace::StateSpace;

/// The paper's model (Table 1), embedded so that the app and the browser build always have it.
pub const ELASTIC_TRANSPORT_TOML: &str =
    include_str!("../../../assets/models/elastic_transport.toml");

/// The paper's physical model (Eqs. 39–40), embedded.
pub const ELASTIC_TRANSPORT_DERIVATIVES_TOML: &str =
    include_str!("../../../assets/models/elastic_transport_derivatives.toml");

/// The shipped models: (file name, contents).
pub const SHIPPED_MODELS: &[(&str, &str)] = &[
    ("elastic_transport.toml", ELASTIC_TRANSPORT_TOML),
    (
        "elastic_transport_derivatives.toml",
        ELASTIC_TRANSPORT_DERIVATIVES_TOML,
    ),
];

/// Largest accepted model file, bytes (64 MiB).
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;

/// Largest accepted magnitude of a matrix entry or a stability derivative.
pub const MAX_ENTRY_ABS: f64 = 1e12;

/// Smallest accepted magnitude of a non-zero matrix entry or stability derivative: below it
/// (1e-200 and less) the balancing of the eigenvalue routines scales the matrix out of range
/// and the frequency responses come out wrong; such an entry is zero to every digit anyway.
pub const MIN_ENTRY_ABS: f64 = 1e-100;

/// Largest accepted number of states.
pub const MAX_STATES: usize = 1000;

/// Largest accepted number of inputs, and of outputs.
pub const MAX_SIGNALS: usize = 64;

/// A defect in a model file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("model {origin}: {field}: {message}")]
pub struct ModelError {
    /// The file (or "`<embedded NAME>`") the model came from.
    pub origin: String,
    /// The field at fault (`B`, `feedback`, `derivatives.M_q`, `file`, `toml`, …).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

/// Stability and control derivatives of Eq. 40 (units: 1/s, 1/s², as in Eq. 39).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct Derivatives {
    /// Z_α/V_T1 (1/s).
    pub Z_alpha_over_V: f64,
    /// 1 + Z_q/V_T1 (—).
    pub one_plus_Zq_over_V: f64,
    /// Z_η1/V_T1 (1/s).
    pub Z_eta_over_V: f64,
    /// Z_η̇1/V_T1 (—); not printed in the paper.
    #[serde(default)]
    pub Z_etadot_over_V: f64,
    /// Z_δE/V_T1 (1/s).
    pub Z_dE_over_V: f64,
    /// Z_δC/V_T1 (1/s).
    pub Z_dC_over_V: f64,
    /// M_α (1/s²).
    pub M_alpha: f64,
    /// M_q (1/s).
    pub M_q: f64,
    /// M_η1 (1/s²).
    pub M_eta: f64,
    /// M_η̇1 (1/s).
    pub M_etadot: f64,
    /// M_δE (1/s²).
    pub M_dE: f64,
    /// M_δC (1/s²).
    pub M_dC: f64,
    /// F_1α (1/s²).
    pub F1_alpha: f64,
    /// F_1q (1/s).
    pub F1_q: f64,
    /// F_1δE (1/s²).
    pub F1_dE: f64,
    /// F_1δC (1/s²).
    pub F1_dC: f64,
    /// ω₁² − F_1η1 (1/s²).
    pub omega1_sq_minus_F1eta: f64,
    /// 2ζ₁ω₁ − F_1η̇1 (1/s).
    pub two_zeta1_omega1_minus_F1etadot: f64,
    /// φ′₁(x), elastic mode slope at the sensor (ft/ft).
    pub phi1_prime: f64,
}

impl Derivatives {
    fn fields(&self) -> [(&'static str, f64); 19] {
        [
            ("Z_alpha_over_V", self.Z_alpha_over_V),
            ("one_plus_Zq_over_V", self.one_plus_Zq_over_V),
            ("Z_eta_over_V", self.Z_eta_over_V),
            ("Z_etadot_over_V", self.Z_etadot_over_V),
            ("Z_dE_over_V", self.Z_dE_over_V),
            ("Z_dC_over_V", self.Z_dC_over_V),
            ("M_alpha", self.M_alpha),
            ("M_q", self.M_q),
            ("M_eta", self.M_eta),
            ("M_etadot", self.M_etadot),
            ("M_dE", self.M_dE),
            ("M_dC", self.M_dC),
            ("F1_alpha", self.F1_alpha),
            ("F1_q", self.F1_q),
            ("F1_dE", self.F1_dE),
            ("F1_dC", self.F1_dC),
            ("omega1_sq_minus_F1eta", self.omega1_sq_minus_F1eta),
            (
                "two_zeta1_omega1_minus_F1etadot",
                self.two_zeta1_omega1_minus_F1etadot,
            ),
            ("phi1_prime", self.phi1_prime),
        ]
    }

    /// The state-space form of Eq. 40: x = [α, q, η₁, η̇₁], u = [δE, δC],
    /// y = [α, q, q′ = q − φ′₁η̇₁].
    pub fn state_space(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                self.Z_alpha_over_V,
                self.one_plus_Zq_over_V,
                self.Z_eta_over_V,
                self.Z_etadot_over_V,
                self.M_alpha,
                self.M_q,
                self.M_eta,
                self.M_etadot,
                0.0,
                0.0,
                0.0,
                1.0,
                self.F1_alpha,
                self.F1_q,
                -self.omega1_sq_minus_F1eta,
                -self.two_zeta1_omega1_minus_F1etadot,
            ],
        );
        let b = DMatrix::from_row_slice(
            4,
            2,
            &[
                self.Z_dE_over_V,
                self.Z_dC_over_V,
                self.M_dE,
                self.M_dC,
                0.0,
                0.0,
                self.F1_dE,
                self.F1_dC,
            ],
        );
        let c = DMatrix::from_row_slice(
            3,
            4,
            &[
                1.0,
                0.0,
                0.0,
                0.0,
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
                1.0,
                0.0,
                -self.phi1_prime,
            ],
        );
        (a, b, c)
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    name: String,
    #[serde(default)]
    description: Option<String>,
    #[serde(default)]
    states: Option<Vec<String>>,
    #[serde(default)]
    inputs: Option<Vec<String>>,
    #[serde(default)]
    outputs: Option<Vec<String>>,
    #[serde(default)]
    feedback: Option<Vec<String>>,
    #[serde(default)]
    followed: Option<Vec<String>>,
    /// A MATLAB `.mat` or NumPy `.npz` file holding A, B, C (D), relative to this file.
    #[serde(default)]
    matrices: Option<String>,
    #[serde(rename = "A", default)]
    a: Option<Vec<Vec<f64>>>,
    #[serde(rename = "B", default)]
    b: Option<Vec<Vec<f64>>>,
    #[serde(rename = "C", default)]
    c: Option<Vec<Vec<f64>>>,
    #[serde(rename = "D", default)]
    d: Option<Vec<Vec<f64>>>,
    #[serde(default)]
    units: Option<Units>,
    #[serde(default)]
    paper: BTreeMap<String, String>,
    #[serde(default)]
    derivatives: Option<Derivatives>,
    #[serde(default)]
    dipole: Option<DipoleSpec>,
}

/// Whose stability derivatives Eqs. 37–38 use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DipoleDerivatives {
    /// This model's own `[derivatives]` table.
    Own,
    /// The paper's Eq. 39 derivatives (the shipped `elastic_transport_derivatives.toml`), for a
    /// state-space model of the same aircraft (the paper's Table 1).
    Eq39,
}

/// The `[dipole]` table: the literal aeroelastic-dipole approximations of Eqs. 37–38 for this
/// model. The dipole is the highest-frequency open-loop mode and the upper-half-plane zero of
/// the second feedback measurement from the second input (q′/δC for the paper) nearest
/// `zero_near_rad_s` (the paper's dipole zero lies near 3 rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct DipoleSpec {
    /// The dipole zero is the upper-half-plane zero nearest this modulus |z| (rad/s).
    pub zero_near_rad_s: f64,
    /// Whose derivatives (default `own` when the model has a `[derivatives]` table).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derivatives: Option<DipoleDerivatives>,
}

impl DipoleSpec {
    /// The derivatives to use: as given, else the model's own.
    pub fn source(&self) -> DipoleDerivatives {
        self.derivatives.unwrap_or(DipoleDerivatives::Own)
    }
}

/// Units of the signals (for axis labels); defaults: inputs rad, outputs as given.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// One unit string per input.
    #[serde(default)]
    pub inputs: Vec<String>,
    /// One unit string per output.
    #[serde(default)]
    pub outputs: Vec<String>,
}

/// A validated aircraft model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Display name.
    pub name: String,
    /// Optional description.
    pub description: Option<String>,
    /// Where it came from (a path or `<embedded …>`).
    pub origin: String,
    /// State names.
    pub states: Vec<String>,
    /// Input names (u).
    pub inputs: Vec<String>,
    /// Output names (rows of C).
    pub outputs: Vec<String>,
    /// Units per input.
    pub input_units: Vec<String>,
    /// Units per output.
    pub output_units: Vec<String>,
    /// The plant.
    pub sys: StateSpace,
    /// Indices (into `outputs`) of the feedback measurements.
    pub feedback: Vec<usize>,
    /// Indices (into `outputs`) of the followed outputs.
    pub followed: Vec<usize>,
    /// The paper's printed values, by key (display only).
    pub paper: BTreeMap<String, String>,
    /// The stability derivatives when the model was given in that form.
    pub derivatives: Option<Derivatives>,
    /// The `[dipole]` table: Eqs. 37–38 are computed only when it is given.
    pub dipole: Option<DipoleSpec>,
    /// Set when the signal names were not in the file and the paper's layout was assumed
    /// ([`PAPER_LAYOUT_NOTE`]); the report prints it.
    pub names_note: Option<String>,
}

/// The matrices of a model read from a data file (MATLAB `.mat`, NumPy `.npz`): A (n×n),
/// B (n×m), C (p×n) and optionally D (p×m), not yet checked against each other or the limits.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelMatrices {
    /// A.
    pub a: DMatrix<f64>,
    /// B.
    pub b: DMatrix<f64>,
    /// C.
    pub c: DMatrix<f64>,
    /// D (absent: zero).
    pub d: Option<DMatrix<f64>>,
}

/// The paper's signal layout, assumed for a matrices file without names when B is n×2 and C
/// is 3×n: inputs, outputs (with units), feedback, followed.
pub const PAPER_INPUTS: [&str; 2] = ["elevator", "canard"];
/// The paper's outputs (rows of C).
pub const PAPER_OUTPUTS: [&str; 3] = ["alpha", "q", "q_cockpit"];
/// Units of [`PAPER_OUTPUTS`].
pub const PAPER_OUTPUT_UNITS: [&str; 3] = ["rad", "rad/s", "rad/s"];
/// The paper's feedback measurements.
pub const PAPER_FEEDBACK: [&str; 2] = ["q", "q_cockpit"];
/// The paper's followed outputs.
pub const PAPER_FOLLOWED: [&str; 2] = ["alpha", "q"];

/// What [`Model::names_note`] says when the paper's layout was assumed.
pub const PAPER_LAYOUT_NOTE: &str = "signal names not given: the paper's layout was assumed \
     (states x1…xn; inputs elevator, canard [rad]; outputs alpha [rad], q [rad/s], q_cockpit \
     [rad/s]; feedback q, q_cockpit; followed alpha, q)";

impl Model {
    /// The paper's model (Table 1).
    pub fn elastic_transport() -> Model {
        // The embedded file is tested to parse; a failure here is a build defect.
        Model::from_toml_str(ELASTIC_TRANSPORT_TOML, "<embedded elastic_transport.toml>")
            .unwrap_or_else(|e| panic!("embedded model is invalid: {e}"))
    }

    /// The repository's model file at `rel_path` (e.g. `assets/models/elastic_transport_96.toml`),
    /// for the unit tests; panics when it does not load.
    #[cfg(test)]
    pub fn repo_file(rel_path: &str) -> Model {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel_path);
        Model::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    /// Loads a model file: a regular file of at most [`MAX_FILE_BYTES`] of UTF-8 text.
    ///
    /// The path is checked before it is opened for reading, and opened non-blocking, so a
    /// FIFO or a device (`/dev/urandom`) is refused instead of blocking or being read without
    /// end.
    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let text = Model::read_text(path)?;
        Model::from_toml_str(&text, &path.display().to_string())
    }

    /// The text of a model file, with the checks of [`Model::load`] (regular file, size,
    /// UTF-8) but not parsed.
    pub fn read_text(path: &Path) -> Result<String, ModelError> {
        let bytes = Model::read_bytes(path)?;
        String::from_utf8(bytes).map_err(|e| ModelError {
            origin: path.display().to_string(),
            field: "file".into(),
            message: format!(
                "not UTF-8 text (invalid byte at offset {}); a model file is TOML text (or a \
                 .mat/.npz data file)",
                e.utf8_error().valid_up_to()
            ),
        })
    }

    /// The bytes of a model file (TOML, `.mat`, `.npz`), with the checks of [`Model::load`]:
    /// a regular file (checked before it is opened, opened non-blocking) of at most
    /// [`MAX_FILE_BYTES`].
    pub fn read_bytes(path: &Path) -> Result<Vec<u8>, ModelError> {
        read_model_bytes(path).map_err(|message| ModelError {
            origin: path.display().to_string(),
            field: "file".into(),
            message,
        })
    }

    /// Parses and validates a model from TOML text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Model, ModelError> {
        Model::from_toml_str_with(text, origin, &mut |file: &str| {
            Err(ModelError {
                origin: origin.to_string(),
                field: "matrices".into(),
                message: format!(
                    "points at the file \"{file}\", which only a loader that can read files \
                     resolves (the command line's --model, the app's \"Load model file…\" from \
                     disk); load the .mat/.npz file itself instead"
                ),
            })
        })
    }

    /// Parses and validates a model from TOML text whose `matrices = "FILE"` (if any) is read
    /// by `load` (given the string as written; it returns the matrices or an error naming
    /// that file and variable). The names, units, `[paper]` and `[dipole]` tables of the TOML
    /// apply to those matrices.
    pub fn from_toml_str_with(
        text: &str,
        origin: &str,
        load: &mut dyn FnMut(&str) -> Result<ModelMatrices, ModelError>,
    ) -> Result<Model, ModelError> {
        let err = |field: &str, message: String| ModelError {
            origin: origin.to_string(),
            field: field.to_string(),
            message,
        };
        if text.len() as u64 > MAX_FILE_BYTES {
            return Err(err(
                "file",
                format!(
                    "{} bytes; the limit is {MAX_FILE_BYTES} bytes (64 MiB)",
                    text.len()
                ),
            ));
        }
        let mut f: ModelFile = toml::from_str(text).map_err(|e| {
            err(
                "toml",
                e.to_string().trim().replace('\n', " ").replace("  ", " "),
            )
        })?;
        let mats = match f.matrices.take() {
            None => None,
            Some(file) => {
                if f.a.is_some()
                    || f.b.is_some()
                    || f.c.is_some()
                    || f.d.is_some()
                    || f.derivatives.is_some()
                {
                    return Err(err(
                        "matrices",
                        "give either matrices = \"FILE\" or the matrices A, B, C (D) / a \
                         [derivatives] table in this file, not both"
                            .into(),
                    ));
                }
                let m = load(&file)?;
                Some((m, format!("{file}: ")))
            }
        };
        build_model(f, origin, mats)
    }

    /// A model from the matrices of a data file alone (`origin` names the file, `name` is
    /// the display name). The signal names default to the paper's layout
    /// ([`PAPER_LAYOUT_NOTE`]) when B is n×2 and C is 3×n; any other shape is refused with a
    /// message saying how to name the signals (a TOML file with `matrices = "FILE"`).
    pub fn from_matrices(
        mats: ModelMatrices,
        origin: &str,
        name: &str,
    ) -> Result<Model, ModelError> {
        let f = ModelFile {
            name: name.to_string(),
            ..Default::default()
        };
        build_model(f, origin, Some((mats, String::new())))
    }

    /// The feedback plant G: feedback measurements from all inputs.
    pub fn feedback_plant(&self) -> StateSpace {
        let cols: Vec<usize> = (0..self.sys.n_inputs()).collect();
        self.sys.select(&self.feedback, &cols)
    }

    /// The followed plant H: followed outputs from all inputs.
    pub fn followed_plant(&self) -> StateSpace {
        let cols: Vec<usize> = (0..self.sys.n_inputs()).collect();
        self.sys.select(&self.followed, &cols)
    }

    /// The paper's printed value for `key`, if the model file carries one.
    pub fn paper_value(&self, key: &str) -> Option<&str> {
        self.paper.get(key).map(|s| s.as_str())
    }

    /// Unit of output `i` ("" when unknown).
    pub fn output_unit(&self, i: usize) -> &str {
        self.output_units.get(i).map(|s| s.as_str()).unwrap_or("")
    }
}

/// Signal names of a model: as given, or (with a matrices file) the paper's layout.
struct Names {
    states: Vec<String>,
    inputs: Vec<String>,
    outputs: Vec<String>,
    feedback: Vec<String>,
    followed: Vec<String>,
    /// Units of the outputs when the paper's layout was assumed for them.
    output_units: Option<Vec<String>>,
    /// Whether any name was assumed.
    assumed: bool,
}

fn strings(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// The names of `f`, completed from the shapes of a matrices file: states `x1…xn`, and the
/// paper's inputs/outputs/feedback/followed when B is n×2 and C is 3×n.
fn names_of(
    f: &mut ModelFile,
    mats: Option<&(ModelMatrices, String)>,
    err: &dyn Fn(&str, String) -> ModelError,
) -> Result<Names, ModelError> {
    let Some((m, pre)) = mats else {
        let take = |v: &mut Option<Vec<String>>, field: &str| {
            v.take().ok_or_else(|| err(field, "missing".into()))
        };
        return Ok(Names {
            states: take(&mut f.states, "states")?,
            inputs: take(&mut f.inputs, "inputs")?,
            outputs: take(&mut f.outputs, "outputs")?,
            feedback: take(&mut f.feedback, "feedback")?,
            followed: take(&mut f.followed, "followed")?,
            output_units: None,
            assumed: false,
        });
    };
    let (n, nc) = (m.a.nrows(), m.a.ncols());
    if n != nc {
        return Err(err(
            &format!("{pre}A"),
            format!("is {n}×{nc}; A must be square (n×n, one row and column per state)"),
        ));
    }
    if n > MAX_STATES {
        return Err(err(
            &format!("{pre}A"),
            format!("{n} states; the limit is {MAX_STATES}"),
        ));
    }
    let (ni, np) = (m.b.ncols(), m.c.nrows());
    let mut assumed = false;
    let states = match f.states.take() {
        Some(s) => s,
        None => {
            assumed = true;
            (1..=n).map(|i| format!("x{i}")).collect()
        }
    };
    let how = || {
        format!(
            "B is {}×{ni} and C is {np}×{}; the paper's default names need B n×2 (inputs \
             elevator, canard) and C 3×n (outputs alpha, q, q_cockpit). Name the signals in a \
             TOML file beside it: name = \"…\", matrices = \"FILE\", inputs = [{ni} names], \
             outputs = [{np} names], feedback = [{ni} of the outputs], followed = [{ni} of the \
             outputs] (states optional)",
            m.b.nrows(),
            m.c.ncols()
        )
    };
    let inputs = match f.inputs.take() {
        Some(v) => v,
        None if ni == 2 => {
            assumed = true;
            strings(&PAPER_INPUTS)
        }
        None => return Err(err(&format!("{pre}B"), how())),
    };
    let (outputs, output_units) = match f.outputs.take() {
        Some(v) => (v, None),
        None if np == 3 => {
            assumed = true;
            (strings(&PAPER_OUTPUTS), Some(strings(&PAPER_OUTPUT_UNITS)))
        }
        None => return Err(err(&format!("{pre}C"), how())),
    };
    let mut role = |v: &mut Option<Vec<String>>, paper: &[&str]| {
        v.take().unwrap_or_else(|| {
            assumed = true;
            strings(paper)
        })
    };
    let feedback = role(&mut f.feedback, &PAPER_FEEDBACK);
    let followed = role(&mut f.followed, &PAPER_FOLLOWED);
    Ok(Names {
        states,
        inputs,
        outputs,
        feedback,
        followed,
        output_units,
        assumed,
    })
}

/// Validates a parsed model file; `mats` are the matrices of its `matrices = "FILE"` (or of
/// a data file loaded alone), with the prefix naming that file in field names.
fn build_model(
    mut f: ModelFile,
    origin: &str,
    mats: Option<(ModelMatrices, String)>,
) -> Result<Model, ModelError> {
    let err = |field: &str, message: String| ModelError {
        origin: origin.to_string(),
        field: field.to_string(),
        message,
    };
    let names = names_of(&mut f, mats.as_ref(), &err)?;
    let n = names.states.len();
    let m = names.inputs.len();
    let p = names.outputs.len();
    if n == 0 {
        return Err(err("states", "at least one state is needed".into()));
    }
    if m == 0 {
        return Err(err("inputs", "at least one input is needed".into()));
    }
    if p == 0 {
        return Err(err("outputs", "at least one output is needed".into()));
    }
    if n > MAX_STATES {
        return Err(err(
            "states",
            format!(
                "{n} states; the limit is {MAX_STATES} (the dense O(n³) kernels would take \
                 ≈ {:.0e} flops per Riccati solve)",
                200.0 * (2.0 * n as f64).powi(3)
            ),
        ));
    }
    for (field, k) in [("inputs", m), ("outputs", p)] {
        if k > MAX_SIGNALS {
            return Err(err(
                field,
                format!("{k} {field}; the limit is {MAX_SIGNALS}"),
            ));
        }
    }
    for (field, list) in [
        ("states", &names.states),
        ("inputs", &names.inputs),
        ("outputs", &names.outputs),
    ] {
        for (i, a) in list.iter().enumerate() {
            if list[..i].contains(a) {
                return Err(err(field, format!("name \"{a}\" appears twice")));
            }
        }
    }
    let (a, b, c, d) = match (mats, &f.derivatives, &f.a, &f.b, &f.c) {
        (Some((mm, pre)), _, _, _, _) => {
            let check = |mat: &DMatrix<f64>,
                         var: &str,
                         (nr, nc): (usize, usize),
                         (rr, cr): (&str, &str)|
             -> Result<(), ModelError> {
                let field = format!("{pre}{var}");
                if mat.nrows() != nr || mat.ncols() != nc {
                    return Err(err(
                        &field,
                        format!(
                            "is {}×{}, expected {nr}×{nc} (one row per {rr}, one column per {cr})",
                            mat.nrows(),
                            mat.ncols()
                        ),
                    ));
                }
                check_entries(mat).map_err(|msg| err(&field, msg))
            };
            check(&mm.a, "A", (n, n), ("state", "state"))?;
            check(&mm.b, "B", (n, m), ("state", "input"))?;
            check(&mm.c, "C", (p, n), ("output", "state"))?;
            if let Some(d) = &mm.d {
                check(d, "D", (p, m), ("output", "input"))?;
            }
            (mm.a, mm.b, mm.c, mm.d)
        }
        (None, Some(der), None, None, None) => {
            for (k, v) in der.fields() {
                if !v.is_finite() {
                    return Err(err(
                        &format!("derivatives.{k}"),
                        format!("{v} is not finite"),
                    ));
                }
                if v != 0.0 && v.abs() < MIN_ENTRY_ABS {
                    return Err(err(
                        &format!("derivatives.{k}"),
                        format!(
                            "{v:e} is below the limit |x| ≥ {MIN_ENTRY_ABS:e} for a non-zero \
                             value (write 0)"
                        ),
                    ));
                }
                if v.abs() > MAX_ENTRY_ABS {
                    return Err(err(
                        &format!("derivatives.{k}"),
                        format!(
                            "{v:e} exceeds the limit |x| ≤ {MAX_ENTRY_ABS:e} (rescale the units)"
                        ),
                    ));
                }
            }
            if n != 4 || m != 2 || p != 3 {
                return Err(err(
                    "derivatives",
                    format!(
                        "the Eq. 40 model has 4 states, 2 inputs, 3 outputs; the file names \
                         {n} states, {m} inputs, {p} outputs"
                    ),
                ));
            }
            let (a, b, c) = der.state_space();
            (a, b, c, None)
        }
        (None, Some(_), _, _, _) => {
            return Err(err(
                "derivatives",
                "give either [derivatives] or the matrices A, B, C, not both".into(),
            ))
        }
        (None, None, a, b, c) => {
            let a = rows_to_matrix(a.as_ref(), n, n, "A", "states", "states")
                .map_err(|(fl, msg)| err(fl, msg))?;
            let b = rows_to_matrix(b.as_ref(), n, m, "B", "states", "inputs")
                .map_err(|(fl, msg)| err(fl, msg))?;
            let c = rows_to_matrix(c.as_ref(), p, n, "C", "outputs", "states")
                .map_err(|(fl, msg)| err(fl, msg))?;
            (a, b, c, None)
        }
    };
    let d = match &f.d {
        None => d,
        Some(_) => Some(
            rows_to_matrix(f.d.as_ref(), p, m, "D", "outputs", "inputs")
                .map_err(|(fl, msg)| err(fl, msg))?,
        ),
    };
    let sys = StateSpace::new(a, b, c, d).map_err(|e| err("matrices", e.to_string()))?;
    let outputs = &names.outputs;
    let index = |field: &str, list: &[String]| -> Result<Vec<usize>, ModelError> {
        let mut out = Vec::new();
        for nm in list {
            let i = outputs.iter().position(|o| o == nm).ok_or_else(|| {
                err(
                    field,
                    format!(
                        "unknown output \"{nm}\" (outputs are: {})",
                        outputs.join(", ")
                    ),
                )
            })?;
            if out.contains(&i) {
                return Err(err(field, format!("output \"{nm}\" appears twice")));
            }
            out.push(i);
        }
        Ok(out)
    };
    let feedback = index("feedback", &names.feedback)?;
    let followed = index("followed", &names.followed)?;
    if feedback.len() != m {
        return Err(err(
            "feedback",
            format!(
                "{} measurements given; both control laws need as many as inputs ({m})",
                feedback.len()
            ),
        ));
    }
    if followed.len() != m {
        return Err(err(
            "followed",
            format!(
                "{} outputs given; model following needs as many as inputs ({m})",
                followed.len()
            ),
        ));
    }
    let units = f.units.unwrap_or_default();
    let input_units = fill_units(&units.inputs, m, "rad");
    let output_units = if units.outputs.is_empty() {
        names.output_units.unwrap_or_else(|| fill_units(&[], p, ""))
    } else {
        fill_units(&units.outputs, p, "")
    };
    if !units.inputs.is_empty() && units.inputs.len() != m {
        return Err(err(
            "units.inputs",
            format!("expected {m} entries, got {}", units.inputs.len()),
        ));
    }
    if !units.outputs.is_empty() && units.outputs.len() != p {
        return Err(err(
            "units.outputs",
            format!("expected {p} entries, got {}", units.outputs.len()),
        ));
    }
    if let Some(d) = &f.dipole {
        if !(d.zero_near_rad_s.is_finite() && d.zero_near_rad_s > 0.0) {
            return Err(err(
                "dipole.zero_near_rad_s",
                format!("{} is not a positive frequency", d.zero_near_rad_s),
            ));
        }
        if d.source() == DipoleDerivatives::Own && f.derivatives.is_none() {
            return Err(err(
                "dipole.derivatives",
                "\"own\" needs a [derivatives] table (or give derivatives = \"eq39\")".into(),
            ));
        }
    }
    Ok(Model {
        name: f.name,
        description: f.description,
        origin: origin.to_string(),
        states: names.states,
        inputs: names.inputs,
        outputs: names.outputs,
        input_units,
        output_units,
        sys,
        feedback,
        followed,
        paper: f.paper,
        derivatives: f.derivatives,
        dipole: f.dipole,
        names_note: names.assumed.then(|| PAPER_LAYOUT_NOTE.to_string()),
    })
}

/// Checks the entries of a matrix against the limits: finite, |x| ≤ [`MAX_ENTRY_ABS`], and 0
/// or |x| ≥ [`MIN_ENTRY_ABS`]; the message names the entry (1-based).
pub fn check_entries(m: &DMatrix<f64>) -> Result<(), String> {
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            check_entry(m[(i, j)], i, j)?;
        }
    }
    Ok(())
}

fn check_entry(v: f64, i: usize, j: usize) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("entry ({}, {}) = {v} is not finite", i + 1, j + 1));
    }
    if v != 0.0 && v.abs() < MIN_ENTRY_ABS {
        return Err(format!(
            "entry ({}, {}) = {v:e} is below the limit |x| ≥ {MIN_ENTRY_ABS:e} for a non-zero \
             entry (write 0)",
            i + 1,
            j + 1
        ));
    }
    if v.abs() > MAX_ENTRY_ABS {
        return Err(format!(
            "entry ({}, {}) = {v:e} exceeds the limit |x| ≤ {MAX_ENTRY_ABS:e} (rescale the units)",
            i + 1,
            j + 1
        ));
    }
    Ok(())
}

/// Reads the bytes of a model file, refusing anything but a regular file of at most
/// [`MAX_FILE_BYTES`]; the error is the message (the caller names the file).
fn read_model_bytes(path: &Path) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let not_regular = |meta: &std::fs::Metadata| -> Option<String> {
        let ft = meta.file_type();
        if ft.is_file() {
            return None;
        }
        let kind = if ft.is_dir() {
            "a folder"
        } else {
            special_kind(&ft)
        };
        Some(format!(
            "is {kind}, not a regular file; give a model file (.toml, .mat, .npz)"
        ))
    };
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read: {e}"))?;
    if let Some(m) = not_regular(&meta) {
        return Err(m);
    }
    let too_big = |len: u64| format!("{len} bytes; the limit is {MAX_FILE_BYTES} bytes (64 MiB)");
    if meta.len() > MAX_FILE_BYTES {
        return Err(too_big(meta.len()));
    }
    let mut opts = std::fs::OpenOptions::new();
    opts.read(true);
    #[cfg(unix)]
    {
        // The path may have been replaced by a FIFO since the check: never block in open.
        use std::os::unix::fs::OpenOptionsExt;
        opts.custom_flags(libc::O_NONBLOCK);
    }
    let file = opts.open(path).map_err(|e| format!("cannot read: {e}"))?;
    let meta = file.metadata().map_err(|e| format!("cannot read: {e}"))?;
    if let Some(m) = not_regular(&meta) {
        return Err(m);
    }
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read: {e}"))?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

#[cfg(unix)]
fn special_kind(ft: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if ft.is_fifo() {
        "a FIFO (named pipe)"
    } else if ft.is_char_device() {
        "a character device"
    } else if ft.is_block_device() {
        "a block device"
    } else if ft.is_socket() {
        "a socket"
    } else {
        "not a plain file"
    }
}

#[cfg(not(unix))]
fn special_kind(_: &std::fs::FileType) -> &'static str {
    "a special file"
}

fn fill_units(given: &[String], n: usize, default: &str) -> Vec<String> {
    (0..n)
        .map(|i| given.get(i).cloned().unwrap_or_else(|| default.to_string()))
        .collect()
}

fn rows_to_matrix(
    rows: Option<&Vec<Vec<f64>>>,
    nr: usize,
    nc: usize,
    name: &'static str,
    row_role: &str,
    col_role: &str,
) -> Result<DMatrix<f64>, (&'static str, String)> {
    let rows = rows.ok_or((name, "missing (or give a [derivatives] table)".to_string()))?;
    if rows.len() != nr {
        return Err((
            name,
            format!(
                "has {} rows, expected {nr} (one per {row_role})",
                rows.len()
            ),
        ));
    }
    for (i, r) in rows.iter().enumerate() {
        if r.len() != nc {
            return Err((
                name,
                format!(
                    "row {} has {} entries, expected {nc} (one per {col_role})",
                    i + 1,
                    r.len()
                ),
            ));
        }
        for (j, v) in r.iter().enumerate() {
            check_entry(*v, i, j).map_err(|msg| (name, msg))?;
        }
    }
    Ok(DMatrix::from_fn(nr, nc, |i, j| rows[i][j]))
}
