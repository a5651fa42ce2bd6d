//! The CPU sweep of a map: the per-design data once ([`ClassicalMapData`], [`MfMapData`]),
//! then every grid point in `f64`, rows in parallel on all cores with rayon natively (work
//! stealing over rows), serially on wasm32; progress and cancellation through
//! [`MapProgress`].

use super::poles::{AnchorPlan, POINT_SWEEPS};
use super::{
    ClassicalMapData, DesignMap, MapDesign, MapError, MapPoint, MapProgress, MapSpec, MfMapData,
};
use crate::core::design::model::Model;
use crate::core::design::plant::PlantAnalysis;

/// Runs `f(iy)` for every row, in parallel natively, collecting rows in order.
fn rows<T: Send>(
    ny: usize,
    progress: Option<&MapProgress>,
    f: impl Fn(usize) -> Result<Vec<T>, MapError> + Sync + Send,
) -> Result<Vec<T>, MapError> {
    let run = |iy: usize| -> Result<Vec<T>, MapError> {
        if progress.is_some_and(|p| p.cancelled()) {
            return Err(MapError::Cancelled);
        }
        let r = f(iy)?;
        if let Some(p) = progress {
            p.add(r.len());
        }
        Ok(r)
    };
    #[cfg(not(target_arch = "wasm32"))]
    let out: Result<Vec<Vec<T>>, MapError> = {
        use rayon::prelude::*;
        (0..ny).into_par_iter().map(run).collect()
    };
    #[cfg(target_arch = "wasm32")]
    let out: Result<Vec<Vec<T>>, MapError> = (0..ny).map(run).collect();
    Ok(out?.into_iter().flatten().collect())
}

/// Runs the map on the CPU (`f64`, rayon over rows natively).
///
/// # Errors
/// [`MapError::InvalidSpec`] for a bad spec, [`MapError::Core`] when a Riccati equation or an
/// eigenvalue problem fails, [`MapError::Cancelled`] when `progress.cancel` is set.
pub fn sweep_cpu(
    model: &Model,
    spec: &MapSpec,
    progress: Option<&MapProgress>,
) -> Result<DesignMap, MapError> {
    spec.validate()?;
    let plant = PlantAnalysis::new(model)?;
    sweep_cpu_with_plant(&plant, model, spec, progress)
}

/// [`sweep_cpu`] with the plant analysis already done.
///
/// # Errors
/// As [`sweep_cpu`].
pub fn sweep_cpu_with_plant(
    plant: &PlantAnalysis,
    model: &Model,
    spec: &MapSpec,
    progress: Option<&MapProgress>,
) -> Result<DesignMap, MapError> {
    spec.validate()?;
    let xs = spec.x.values();
    let ys = spec.y.values();
    let points = match spec.design {
        MapDesign::Classical => {
            let data = ClassicalMapData::new(plant, spec)?;
            let nx = xs.len();
            let gains_at = |idx: usize| spec.classical_gains_at(xs[idx % nx], ys[idx / nx]);
            let plan = AnchorPlan::new(nx, ys.len());
            let anchors = data.anchor_poles(&plan, gains_at)?;
            rows(ys.len(), progress, |iy| {
                (0..nx)
                    .map(|ix| {
                        let idx = iy * nx + ix;
                        let gains = gains_at(idx);
                        let guess = &anchors[plan.nearest(idx)];
                        let poles = data.poles_from(&gains, guess, POINT_SWEEPS)?;
                        Ok(data.point_with_poles(&gains, &poles))
                    })
                    .collect()
            })?
        }
        MapDesign::ModelFollowing => mf_points(plant, model, spec, progress)?,
    };
    Ok(DesignMap {
        spec: *spec,
        x_values: xs,
        y_values: ys,
        points,
        has_delay_margin: spec.delay_margin,
    })
}

/// `f` over `v` in parallel natively (rayon), in order; serially on wasm32.
pub(super) fn par_map<I: Copy + Sync, T: Send>(
    v: &[I],
    f: impl Fn(I) -> Result<T, MapError> + Sync + Send,
) -> Result<Vec<T>, MapError> {
    #[cfg(not(target_arch = "wasm32"))]
    {
        use rayon::prelude::*;
        v.par_iter().map(|&x| f(x)).collect()
    }
    #[cfg(target_arch = "wasm32")]
    {
        v.iter().map(|&x| f(x)).collect()
    }
}

fn mf_points(
    plant: &PlantAnalysis,
    model: &Model,
    spec: &MapSpec,
    progress: Option<&MapProgress>,
) -> Result<Vec<MapPoint>, MapError> {
    let data = MfMapData::new(plant, model, spec)?;
    rows(spec.y.count, progress, |iy| {
        (0..spec.x.count)
            .map(|ix| {
                let (ir, iq) = data.indices(ix, iy);
                data.point(ir, iq)
            })
            .collect()
    })
}
