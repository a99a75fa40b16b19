//! Finding the fleet file: `<resources>/fleet.toml`, with the resource location
//! given as a `file:///` or `file:/` URI (percent-encoded or not, trailing slash
//! or not) or a plain path; when it is NULL or does not lead to the file, the
//! `resources/` folder next to `binaries/<platform>/` of this shared library.

use comanip_fleet::Fleet;
use std::path::{Path, PathBuf};

/// A fleet loaded for an instance.
pub struct Loaded {
    /// Path of the fleet file.
    pub path: PathBuf,
    /// Its text (part of the GUID).
    pub text: String,
    /// Parsed fleet.
    pub fleet: Fleet,
}

fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = std::str::from_utf8(&b[i + 1..i + 3]).ok();
            if let Some(v) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The directory a resource location names (`None` for other schemes).
pub fn uri_to_dir(uri: &str) -> Option<PathBuf> {
    let rest = if let Some(r) = uri.strip_prefix("file://") {
        // file:///abs or file://localhost/abs
        if r.starts_with('/') {
            r.to_string()
        } else {
            let slash = r.find('/')?;
            let host = &r[..slash];
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return None;
            }
            r[slash..].to_string()
        }
    } else if let Some(r) = uri.strip_prefix("file:") {
        r.to_string()
    } else if uri.contains("://") {
        return None;
    } else {
        uri.to_string()
    };
    let p = percent_decode(&rest);
    let p = p.trim_end_matches('/');
    Some(PathBuf::from(if p.is_empty() { "/" } else { p }))
}

#[repr(C)]
struct DlInfo {
    dli_fname: *const std::ffi::c_char,
    dli_fbase: *mut std::ffi::c_void,
    dli_sname: *const std::ffi::c_char,
    dli_saddr: *mut std::ffi::c_void,
}

extern "C" {
    fn dladdr(addr: *const std::ffi::c_void, info: *mut DlInfo) -> std::ffi::c_int;
}

/// `resources/` of the FMU this shared library was unpacked from
/// (`<fmu>/binaries/<platform>/<id>.so` → `<fmu>/resources`).
fn own_resources() -> Option<PathBuf> {
    let mut info = DlInfo {
        dli_fname: std::ptr::null(),
        dli_fbase: std::ptr::null_mut(),
        dli_sname: std::ptr::null(),
        dli_saddr: std::ptr::null_mut(),
    };
    let addr = own_resources as *const std::ffi::c_void;
    // SAFETY: dladdr only reads `addr` (a function of this library) and fills
    // `info`; dli_fname, when set, is a NUL-terminated string owned by the loader.
    let fname = unsafe {
        if dladdr(addr, &mut info) == 0 || info.dli_fname.is_null() {
            return None;
        }
        std::ffi::CStr::from_ptr(info.dli_fname)
    };
    let so = PathBuf::from(fname.to_string_lossy().into_owned());
    let so = so.canonicalize().unwrap_or(so);
    Some(so.parent()?.parent()?.parent()?.join("resources"))
}

fn read(dir: &Path) -> Result<(PathBuf, String), String> {
    let path = dir.join("fleet.toml");
    std::fs::read_to_string(&path)
        .map(|t| (path.clone(), t))
        .map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// Loads the fleet for an instance (see the module doc for the search order).
pub fn load_fleet(location: Option<&str>) -> Result<Loaded, String> {
    let mut tried = Vec::new();
    let mut found = None;
    if let Some(loc) = location.filter(|l| !l.is_empty()) {
        match uri_to_dir(loc) {
            Some(d) => match read(&d) {
                Ok(x) => found = Some(x),
                Err(e) => tried.push(e),
            },
            None => tried.push(format!("unsupported resource location {loc}")),
        }
    }
    if found.is_none() {
        match own_resources().map(|d| read(&d)) {
            Some(Ok(x)) => found = Some(x),
            Some(Err(e)) => tried.push(e),
            None => tried.push("cannot locate this shared library".into()),
        }
    }
    let (path, text) = found.ok_or_else(|| format!("no fleet file: {}", tried.join("; ")))?;
    let fleet = comanip_fleet::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Loaded { path, text, fleet })
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn uris() {
        let p = |s: &str| uri_to_dir(s).map(|p| p.to_string_lossy().into_owned());
        assert_eq!(
            p("file:///a/b%20c/resources/").as_deref(),
            Some("/a/b c/resources")
        );
        assert_eq!(p("file:/a/b/resources").as_deref(), Some("/a/b/resources"));
        assert_eq!(p("file://localhost/a/r").as_deref(), Some("/a/r"));
        assert_eq!(p("/plain/path/").as_deref(), Some("/plain/path"));
        assert_eq!(p("file:///x%2").as_deref(), Some("/x%2"));
        assert_eq!(p("http://host/x"), None);
        assert_eq!(p("file://otherhost/x"), None);
    }
}
