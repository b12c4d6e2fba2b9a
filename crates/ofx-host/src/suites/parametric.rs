//! `OfxParametricParameterSuite` v1: the curves of parametric parameters (colour lookups, hue
//! curves). A curve is its control points, sorted by position; its value between two points is
//! the straight line through them, and it holds its end values outside (curves do not animate
//! in this host: the time argument is ignored). Plugins set their default points in describe,
//! on the descriptor; instances start from them, and a program or a pipeline replaces them
//! ([`Curve::parse`], `Instance::set_curve`).

use std::ffi::{c_double, c_int};

use interaxial_ofx_abi::*;

use super::guarded;
use super::param::param;
use crate::effect::{Param, lock, name};

pub(crate) static SUITE: OfxParametricParameterSuiteV1 = OfxParametricParameterSuiteV1 {
    parametricParamGetValue: Some(get_value),
    parametricParamGetNControlPoints: Some(get_count),
    parametricParamGetNthControlPoint: Some(get_nth),
    parametricParamSetNthControlPoint: Some(set_nth),
    parametricParamAddControlPoint: Some(add_point),
    parametricParamDeleteControlPoint: Some(delete_point),
    parametricParamDeleteAllControlPoints: Some(delete_all),
};

/// One curve: control points `(position, value)`, sorted by position.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Curve(Vec<(f64, f64)>);

impl Curve {
    /// A curve through `points` (any order); `Err` for a non-finite number.
    pub fn new(mut points: Vec<(f64, f64)>) -> Result<Self, String> {
        if points.iter().any(|(x, y)| !x.is_finite() || !y.is_finite()) {
            return Err("a control point is not two finite numbers".into());
        }
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Self(points))
    }

    /// Reads `"x y, x y, …"` (position and value of each control point); an empty text is a
    /// curve without points.
    pub fn parse(text: &str) -> Result<Self, String> {
        let points = text
            .split(',')
            .map(str::trim)
            .filter(|point| !point.is_empty())
            .map(|point| {
                let numbers: Vec<f64> =
                    point.split_whitespace().map(str::parse).collect::<Result<_, _>>().map_err(|_| {
                        format!("`{point}` is not a control point `position value` (two numbers)")
                    })?;
                match numbers[..] {
                    [x, y] => Ok((x, y)),
                    _ => Err(format!("`{point}` is not a control point `position value` (two numbers)")),
                }
            })
            .collect::<Result<Vec<_>, String>>()?;
        Self::new(points)
    }

    /// The text [`Curve::parse`] reads.
    pub fn text(&self) -> String {
        self.0.iter().map(|(x, y)| format!("{x} {y}")).collect::<Vec<_>>().join(", ")
    }

    /// The control points.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.0
    }

    /// The value at `position` (0 for a curve without points).
    pub fn at(&self, position: f64) -> f64 {
        let after = self.0.partition_point(|(x, _)| *x <= position);
        match (after.checked_sub(1).map(|i| self.0[i]), self.0.get(after)) {
            (Some((_, y)), None) | (None, Some(&(_, y))) => y,
            (Some((x0, y0)), Some(&(x1, y1))) => y0 + (y1 - y0) * (position - x0) / (x1 - x0),
            (None, None) => 0.0,
        }
    }
}

/// The number of curves of a parametric parameter.
pub(crate) fn dimension(param: &Param) -> usize {
    param.props.int(name(kOfxParamPropParametricDimension)).unwrap_or(1).clamp(1, 64) as usize
}

/// Runs `f` on curve `index` of the parametric parameter behind `handle`.
fn with_curve(
    handle: OfxParamHandle,
    index: c_int,
    call: &str,
    f: impl FnOnce(&mut Curve) -> OfxStatus,
) -> OfxStatus {
    guarded(|| {
        // SAFETY: used only during this call.
        let param = match unsafe { param(handle, call) } {
            Ok(param) => param,
            Err(status) => return status,
        };
        if param.param_type != name(kOfxParamTypeParametric) {
            crate::report::note(format!("{call} on parameter {} of type {}", param.name, param.param_type));
            return kOfxStatErrBadHandle;
        }
        let count = dimension(param);
        let Some(index) = usize::try_from(index).ok().filter(|i| *i < count) else {
            return kOfxStatErrBadIndex;
        };
        let mut curves = lock(&param.curves);
        if curves.len() < count {
            curves.resize(count, Curve::default());
        }
        f(&mut curves[index])
    })
}

fn write<T>(out: *mut T, value: T) -> OfxStatus {
    // SAFETY: the plugin's output pointer; `write_out` checks it for null.
    if unsafe { super::write_out(out, value) } { kOfxStatOK } else { kOfxStatErrValue }
}

unsafe extern "C" fn get_value(
    handle: OfxParamHandle,
    index: c_int,
    _time: OfxTime,
    position: c_double,
    out: *mut c_double,
) -> OfxStatus {
    with_curve(handle, index, "parametricParamGetValue", |curve| write(out, curve.at(position)))
}

unsafe extern "C" fn get_count(
    handle: OfxParamHandle,
    index: c_int,
    _time: c_double,
    out: *mut c_int,
) -> OfxStatus {
    with_curve(handle, index, "parametricParamGetNControlPoints", |curve| write(out, curve.0.len() as c_int))
}

unsafe extern "C" fn get_nth(
    handle: OfxParamHandle,
    index: c_int,
    _time: c_double,
    nth: c_int,
    key: *mut c_double,
    value: *mut c_double,
) -> OfxStatus {
    with_curve(handle, index, "parametricParamGetNthControlPoint", |curve| {
        let Some(&(x, y)) = usize::try_from(nth).ok().and_then(|n| curve.0.get(n)) else {
            return kOfxStatErrBadIndex;
        };
        let status = write(key, x);
        if status == kOfxStatOK { write(value, y) } else { status }
    })
}

unsafe extern "C" fn set_nth(
    handle: OfxParamHandle,
    index: c_int,
    _time: c_double,
    nth: c_int,
    key: c_double,
    value: c_double,
    _add_key: bool,
) -> OfxStatus {
    with_curve(handle, index, "parametricParamSetNthControlPoint", |curve| {
        let Some(n) = usize::try_from(nth).ok().filter(|n| *n < curve.0.len()) else {
            return kOfxStatErrBadIndex;
        };
        let mut points = curve.0.clone();
        points[n] = (key, value);
        match Curve::new(points) {
            Ok(moved) => {
                *curve = moved;
                kOfxStatOK
            }
            Err(_) => kOfxStatErrValue,
        }
    })
}

unsafe extern "C" fn add_point(
    handle: OfxParamHandle,
    index: c_int,
    _time: c_double,
    key: c_double,
    value: c_double,
    _add_key: bool,
) -> OfxStatus {
    with_curve(handle, index, "parametricParamAddControlPoint", |curve| {
        let mut points = curve.0.clone();
        points.push((key, value));
        match Curve::new(points) {
            Ok(added) => {
                *curve = added;
                kOfxStatOK
            }
            Err(_) => kOfxStatErrValue,
        }
    })
}

unsafe extern "C" fn delete_point(handle: OfxParamHandle, index: c_int, nth: c_int) -> OfxStatus {
    with_curve(handle, index, "parametricParamDeleteControlPoint", |curve| {
        match usize::try_from(nth).ok().filter(|n| *n < curve.0.len()) {
            Some(n) => {
                curve.0.remove(n);
                kOfxStatOK
            }
            None => kOfxStatErrBadIndex,
        }
    })
}

unsafe extern "C" fn delete_all(handle: OfxParamHandle, index: c_int) -> OfxStatus {
    with_curve(handle, index, "parametricParamDeleteAllControlPoints", |curve| {
        curve.0.clear();
        kOfxStatOK
    })
}

#[cfg(test)]
mod tests {
    use super::Curve;

    #[test]
    fn curves_are_straight_between_points_and_flat_outside() {
        let curve = Curve::parse("1 0, 0 1, 0.5 0.25").unwrap();
        assert_eq!(curve.points(), [(0.0, 1.0), (0.5, 0.25), (1.0, 0.0)]);
        assert_eq!(curve.at(-1.0), 1.0);
        assert_eq!(curve.at(0.25), 0.625);
        assert_eq!(curve.at(2.0), 0.0);
        assert_eq!(Curve::parse(&curve.text()).unwrap(), curve);
        assert_eq!(Curve::parse("").unwrap().at(0.5), 0.0);
        assert!(Curve::parse("0 1 2").unwrap_err().contains("`0 1 2`"));
        assert!(Curve::parse("0 x").is_err());
    }
}
