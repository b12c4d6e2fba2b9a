//! Typed, N-dimensional OpenFX property sets, as the host keeps them.
//!
//! Each [`PropertySet`] maps property names to a typed vector of values. Sets owned by the host
//! (the host description, images) are *closed*: a plugin may only read or write the properties
//! predefined on them. Descriptor and instance sets are *open*: a plugin may add properties of its
//! own. Every failure is a [`PropError`], which the property suite turns into an OFX status; no
//! input from a plugin can make these functions panic.

use std::collections::BTreeMap;
use std::ffi::{CStr, CString, c_char};
use std::sync::Mutex;

/// The four OFX property types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PropType {
    /// `void *` values.
    Pointer,
    /// `char *` values (UTF-8, NUL-terminated).
    String,
    /// `double` values.
    Double,
    /// `int` values.
    Int,
}

/// The values of one property.
#[derive(Debug, Clone, PartialEq)]
pub enum PropValues {
    /// Pointers, stored as addresses.
    Pointer(Vec<usize>),
    /// Strings, kept NUL-terminated so the plugin can borrow them.
    String(Vec<CString>),
    /// Doubles.
    Double(Vec<f64>),
    /// Ints.
    Int(Vec<i32>),
}

impl PropValues {
    /// This vector's type.
    pub fn prop_type(&self) -> PropType {
        match self {
            Self::Pointer(_) => PropType::Pointer,
            Self::String(_) => PropType::String,
            Self::Double(_) => PropType::Double,
            Self::Int(_) => PropType::Int,
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Self::Pointer(v) => v.len(),
            Self::String(v) => v.len(),
            Self::Double(v) => v.len(),
            Self::Int(v) => v.len(),
        }
    }

    /// Whether there are no values (for the test driver, which makes this type public).
    #[cfg(feature = "testing")]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// An empty vector of `prop_type`.
    pub fn empty(prop_type: PropType) -> Self {
        match prop_type {
            PropType::Pointer => Self::Pointer(Vec::new()),
            PropType::String => Self::String(Vec::new()),
            PropType::Double => Self::Double(Vec::new()),
            PropType::Int => Self::Int(Vec::new()),
        }
    }

    /// String values from Rust strings (interior NULs are dropped).
    pub fn strings<S: AsRef<str>>(values: &[S]) -> Self {
        Self::String(values.iter().map(|s| c_string(s.as_ref())).collect())
    }
}

/// A Rust string as a C string, without interior NULs.
pub fn c_string(text: &str) -> CString {
    CString::new(text.replace('\0', "")).unwrap_or_default()
}

/// One value of any type, as passed by `propSet*` / returned by `propGet*`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PropValue<'a> {
    /// A pointer.
    Pointer(usize),
    /// A string.
    String(&'a CStr),
    /// A double.
    Double(f64),
    /// An int.
    Int(i32),
}

impl PropValue<'_> {
    fn prop_type(&self) -> PropType {
        match self {
            Self::Pointer(_) => PropType::Pointer,
            Self::String(_) => PropType::String,
            Self::Double(_) => PropType::Double,
            Self::Int(_) => PropType::Int,
        }
    }
}

/// Why a property access failed; each maps to one OFX status.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PropError {
    /// The set has no property of that name (`kOfxStatErrUnknown`).
    #[error("unknown property")]
    Unknown,
    /// The index is outside the property's dimension (`kOfxStatErrBadIndex`).
    #[error("index {index} outside dimension {dimension}")]
    BadIndex {
        /// The index asked for.
        index: i64,
        /// The property's dimension.
        dimension: usize,
    },
    /// The property has another type (`kOfxStatErrValue`).
    #[error("property is of type {found:?}, accessed as {asked:?}")]
    WrongType {
        /// The property's type.
        found: PropType,
        /// The type of the access.
        asked: PropType,
    },
    /// The plugin may not write this property (`kOfxStatErrValue`).
    #[error("property is read-only for plugins")]
    ReadOnly,
}

/// A property's values and rules.
#[derive(Debug, Clone)]
struct Property {
    values: PropValues,
    defaults: PropValues,
    /// `Some(n)`: exactly `n` values; `None`: any number.
    dimension: Option<usize>,
    plugin_writable: bool,
}

/// Whether a plugin may add properties to a set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Openness {
    /// Only predefined properties exist.
    Closed,
    /// Writing an unknown name creates it.
    Open,
}

/// A named property set. Interior mutability so a plugin may use it from several threads.
#[derive(Debug)]
pub struct PropertySet {
    what: String,
    openness: Openness,
    props: Mutex<BTreeMap<String, Property>>,
}

impl PropertySet {
    /// An empty set; `what` names it in reports ("effect descriptor net.sf.invert").
    pub fn new(what: impl Into<String>, openness: Openness) -> Self {
        Self { what: what.into(), openness, props: Mutex::new(BTreeMap::new()) }
    }

    /// What this set belongs to, for reports.
    pub fn what(&self) -> &str {
        &self.what
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<String, Property>> {
        // A panic while the lock was held cannot leave a map half-updated in a way that matters.
        self.props.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Defines (or redefines) a property with its default values. `fixed`: the dimension is
    /// exactly the defaults' length. `plugin_writable`: plugins may set it.
    pub fn define(&self, name: &str, values: PropValues, fixed: bool, plugin_writable: bool) {
        let dimension = fixed.then(|| values.len());
        let property = Property { defaults: values.clone(), values, dimension, plugin_writable };
        self.lock().insert(name.to_owned(), property);
    }

    /// Host-side write of a whole property (creates it, plugin-writable, variable dimension,
    /// when missing; keeps its rules otherwise).
    pub fn set_all(&self, name: &str, values: PropValues) {
        let mut props = self.lock();
        match props.get_mut(name) {
            Some(property) => property.values = values,
            None => {
                let property =
                    Property { defaults: values.clone(), values, dimension: None, plugin_writable: true };
                props.insert(name.to_owned(), property);
            }
        }
    }

    /// Host-side read of a whole property.
    pub fn get_all(&self, name: &str) -> Option<PropValues> {
        self.lock().get(name).map(|p| p.values.clone())
    }

    /// The names of all properties, sorted.
    pub fn names(&self) -> Vec<String> {
        self.lock().keys().cloned().collect()
    }

    /// First string value, if the property exists, is a string and is non-empty.
    pub fn string(&self, name: &str) -> Option<String> {
        match self.get_all(name)? {
            PropValues::String(v) => v.first().map(|s| s.to_string_lossy().into_owned()),
            _ => None,
        }
    }

    /// All string values, empty when missing or not strings.
    pub fn strings(&self, name: &str) -> Vec<String> {
        match self.get_all(name) {
            Some(PropValues::String(v)) => v.iter().map(|s| s.to_string_lossy().into_owned()).collect(),
            _ => Vec::new(),
        }
    }

    /// First int value.
    pub fn int(&self, name: &str) -> Option<i32> {
        match self.get_all(name)? {
            PropValues::Int(v) => v.first().copied(),
            _ => None,
        }
    }

    /// All double values (ints converted), empty when missing.
    pub fn doubles(&self, name: &str) -> Vec<f64> {
        match self.get_all(name) {
            Some(PropValues::Double(v)) => v,
            Some(PropValues::Int(v)) => v.into_iter().map(f64::from).collect(),
            _ => Vec::new(),
        }
    }

    /// All int values, empty when missing or not ints.
    pub fn ints(&self, name: &str) -> Vec<i32> {
        match self.get_all(name) {
            Some(PropValues::Int(v)) => v,
            _ => Vec::new(),
        }
    }

    /// Plugin-side write of one value (`propSet*`).
    pub fn plugin_set(&self, name: &str, index: i32, value: PropValue<'_>) -> Result<(), PropError> {
        let mut props = self.lock();
        let property = match props.get_mut(name) {
            Some(property) => property,
            None if self.openness == Openness::Open => {
                let fresh = Property {
                    values: PropValues::empty(value.prop_type()),
                    defaults: PropValues::empty(value.prop_type()),
                    dimension: None,
                    plugin_writable: true,
                };
                props.entry(name.to_owned()).or_insert(fresh)
            }
            None => return Err(PropError::Unknown),
        };
        if !property.plugin_writable {
            return Err(PropError::ReadOnly);
        }
        let found = property.values.prop_type();
        if found != value.prop_type() {
            return Err(PropError::WrongType { found, asked: value.prop_type() });
        }
        let len = property.values.len();
        let limit = property.dimension.unwrap_or(MAX_VARIABLE_DIMENSION);
        let slot = usize::try_from(index).ok().filter(|&i| i < limit);
        let Some(slot) = slot else {
            return Err(PropError::BadIndex { index: index.into(), dimension: len });
        };
        store(&mut property.values, slot, value);
        Ok(())
    }

    /// Plugin-side write of `count` values at once (`propSet*N`): replaces the whole vector.
    pub fn plugin_set_all(&self, name: &str, values: PropValues) -> Result<(), PropError> {
        let mut props = self.lock();
        let asked = values.prop_type();
        match props.get_mut(name) {
            Some(property) => {
                if !property.plugin_writable {
                    return Err(PropError::ReadOnly);
                }
                let found = property.values.prop_type();
                if found != asked {
                    return Err(PropError::WrongType { found, asked });
                }
                if let Some(dimension) = property.dimension
                    && values.len() > dimension
                {
                    return Err(PropError::BadIndex { index: values.len() as i64 - 1, dimension });
                }
                property.values = merge_prefix(&property.values, values);
                Ok(())
            }
            None if self.openness == Openness::Open => {
                let property = Property {
                    defaults: PropValues::empty(asked),
                    values,
                    dimension: None,
                    plugin_writable: true,
                };
                props.insert(name.to_owned(), property);
                Ok(())
            }
            None => Err(PropError::Unknown),
        }
    }

    /// Plugin-side read of one value (`propGet*`). Strings come back as a pointer that stays
    /// valid until the property is next written or the set is dropped.
    pub fn plugin_get(&self, name: &str, index: i32, asked: PropType) -> Result<RawValue, PropError> {
        let props = self.lock();
        let property = props.get(name).ok_or(PropError::Unknown)?;
        let found = property.values.prop_type();
        let len = property.values.len();
        let slot = usize::try_from(index).ok().filter(|&i| i < len);
        // An int read of a double property (or the reverse) is a plugin bug; refuse it.
        if found != asked {
            return Err(PropError::WrongType { found, asked });
        }
        let slot = slot.ok_or(PropError::BadIndex { index: index.into(), dimension: len })?;
        Ok(match &property.values {
            PropValues::Pointer(v) => RawValue::Pointer(v[slot]),
            PropValues::String(v) => RawValue::String(v[slot].as_ptr()),
            PropValues::Double(v) => RawValue::Double(v[slot]),
            PropValues::Int(v) => RawValue::Int(v[slot]),
        })
    }

    /// Number of values (`propGetDimension`).
    pub fn dimension(&self, name: &str) -> Result<usize, PropError> {
        self.lock().get(name).map(|p| p.values.len()).ok_or(PropError::Unknown)
    }

    /// Restores the defaults (`propReset`).
    pub fn reset(&self, name: &str) -> Result<(), PropError> {
        let mut props = self.lock();
        let property = props.get_mut(name).ok_or(PropError::Unknown)?;
        property.values = property.defaults.clone();
        Ok(())
    }
}

/// A value read for a plugin; strings are borrowed pointers into the set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RawValue {
    /// A pointer.
    Pointer(usize),
    /// A NUL-terminated string owned by the set.
    String(*const c_char),
    /// A double.
    Double(f64),
    /// An int.
    Int(i32),
}

/// The largest index + 1 a plugin may write in a variable-dimension property.
const MAX_VARIABLE_DIMENSION: usize = 4096;

/// Writes one value at `slot`; a write past the end of a variable-dimension property grows it,
/// filling any skipped slots with zeros, empty strings or null pointers (plugins such as
/// openfx-misc's ColorLookup set the colour of curve 1 before that of curve 0).
fn store(values: &mut PropValues, slot: usize, value: PropValue<'_>) {
    fn put<T: Clone + Default>(v: &mut Vec<T>, slot: usize, item: T) {
        if slot >= v.len() {
            v.resize(slot + 1, T::default());
        }
        v[slot] = item;
    }
    match (values, value) {
        (PropValues::Pointer(v), PropValue::Pointer(x)) => put(v, slot, x),
        (PropValues::String(v), PropValue::String(x)) => put(v, slot, x.to_owned()),
        (PropValues::Double(v), PropValue::Double(x)) => put(v, slot, x),
        (PropValues::Int(v), PropValue::Int(x)) => put(v, slot, x),
        _ => {} // types were checked by the caller
    }
}

/// `new` written over the start of `old`: `propSet*N` with fewer values than a fixed
/// dimension keeps the rest; a variable-dimension property becomes exactly `new`.
fn merge_prefix(old: &PropValues, new: PropValues) -> PropValues {
    fn merge<T: Clone>(old: &[T], mut new: Vec<T>) -> Vec<T> {
        if new.len() < old.len() && !new.is_empty() {
            new.extend_from_slice(&old[new.len()..]);
        }
        new
    }
    match (old, new) {
        (PropValues::Pointer(o), PropValues::Pointer(n)) => PropValues::Pointer(merge(o, n)),
        (PropValues::String(o), PropValues::String(n)) => PropValues::String(merge(o, n)),
        (PropValues::Double(o), PropValues::Double(n)) => PropValues::Double(merge(o, n)),
        (PropValues::Int(o), PropValues::Int(n)) => PropValues::Int(merge(o, n)),
        (_, n) => n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_sets_refuse_unknown_names_and_open_sets_grow() {
        let closed = PropertySet::new("host", Openness::Closed);
        closed.define("OfxPropName", PropValues::strings(&["interaxial"]), true, false);
        assert_eq!(closed.plugin_set("Nope", 0, PropValue::Int(1)), Err(PropError::Unknown));
        assert_eq!(closed.plugin_get("Nope", 0, PropType::Int), Err(PropError::Unknown));
        assert_eq!(closed.plugin_set("OfxPropName", 0, PropValue::String(c"x")), Err(PropError::ReadOnly));

        let open = PropertySet::new("descriptor", Openness::Open);
        open.plugin_set("Mine", 0, PropValue::Int(3)).unwrap();
        open.plugin_set("Mine", 1, PropValue::Int(4)).unwrap();
        assert_eq!(open.ints("Mine"), vec![3, 4]);
        // Skipping indices grows the property, filling the gap with zeros.
        open.plugin_set("Mine", 4, PropValue::Int(7)).unwrap();
        assert_eq!(open.ints("Mine"), vec![3, 4, 0, 0, 7]);
        let far = open.plugin_set("Mine", MAX_VARIABLE_DIMENSION as i32, PropValue::Int(0));
        assert!(matches!(far, Err(PropError::BadIndex { .. })));
        assert!(matches!(open.plugin_set("Mine", -1, PropValue::Int(0)), Err(PropError::BadIndex { .. })));
    }

    #[test]
    fn types_and_fixed_dimensions_are_enforced() {
        let set = PropertySet::new("clip", Openness::Open);
        set.define("OfxImageClipPropOptional", PropValues::Int(vec![0]), true, true);
        let wrong = set.plugin_set("OfxImageClipPropOptional", 0, PropValue::Double(1.0));
        assert!(matches!(wrong, Err(PropError::WrongType { found: PropType::Int, asked: PropType::Double })));
        assert!(set.plugin_set("OfxImageClipPropOptional", 1, PropValue::Int(1)).is_err());
        assert!(set.plugin_get("OfxImageClipPropOptional", 0, PropType::Double).is_err());
        assert!(set.plugin_get("OfxImageClipPropOptional", 1, PropType::Int).is_err());
        set.plugin_set("OfxImageClipPropOptional", 0, PropValue::Int(1)).unwrap();
        assert_eq!(set.plugin_get("OfxImageClipPropOptional", 0, PropType::Int), Ok(RawValue::Int(1)));
        set.reset("OfxImageClipPropOptional").unwrap();
        assert_eq!(set.int("OfxImageClipPropOptional"), Some(0));
    }

    #[test]
    fn set_n_on_a_fixed_property_keeps_the_tail() {
        let set = PropertySet::new("param", Openness::Open);
        set.define("OfxParamPropDefault", PropValues::Double(vec![1.0, 2.0, 3.0]), true, true);
        set.plugin_set_all("OfxParamPropDefault", PropValues::Double(vec![9.0])).unwrap();
        assert_eq!(set.doubles("OfxParamPropDefault"), vec![9.0, 2.0, 3.0]);
        let too_many = PropValues::Double(vec![0.0; 4]);
        assert!(set.plugin_set_all("OfxParamPropDefault", too_many).is_err());
    }

    #[test]
    fn string_pointers_point_at_the_stored_value() {
        let set = PropertySet::new("param", Openness::Open);
        set.plugin_set("OfxPropLabel", 0, PropValue::String(c"Gain")).unwrap();
        let RawValue::String(ptr) = set.plugin_get("OfxPropLabel", 0, PropType::String).unwrap() else {
            panic!("not a string");
        };
        // SAFETY: the set is alive and the property was not written since the read.
        let text = unsafe { CStr::from_ptr(ptr) };
        assert_eq!(text, c"Gain");
    }
}
