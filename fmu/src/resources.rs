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

/// The directory a resource location names (`None` for other schemes), read the
/// way this platform's importers write it (see [`uri_to_dir_for`]).
pub fn uri_to_dir(uri: &str) -> Option<PathBuf> {
    uri_to_dir_for(uri, cfg!(windows)).map(PathBuf::from)
}

/// The directory a resource location names, as a string: `file:///abs`,
/// `file://localhost/abs`, `file:/abs` or a plain path, percent-decoded, without
/// trailing slashes. With `windows`, a drive letter after the URI's slash is the
/// path's start (`file:///C:/dir/` → `C:/dir`; wine passes `file:///Z:/…`).
pub fn uri_to_dir_for(uri: &str, windows: bool) -> Option<String> {
    let rest = if let Some(r) = uri.strip_prefix("file://") {
        // file:///abs or file://localhost/abs
        if r.starts_with('/') {
            r
        } else {
            let slash = r.find('/')?;
            let host = &r[..slash];
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return None;
            }
            &r[slash..]
        }
    } else if let Some(r) = uri.strip_prefix("file:") {
        r
    } else if uri.contains("://") {
        return None;
    } else {
        uri
    };
    let decoded = percent_decode(rest);
    let mut p = decoded.as_str();
    if windows && is_drive(p.get(1..)) {
        p = &p[1..];
    }
    let trimmed = p.trim_end_matches(['/', '\\']);
    Some(if trimmed.is_empty() {
        "/".into()
    } else if windows && is_drive(Some(trimmed)) && trimmed.len() == 2 {
        format!("{trimmed}/") // "C:" alone is the drive's current directory
    } else {
        trimmed.into()
    })
}

/// Whether `s` starts with a drive letter and a colon (`C:`…).
fn is_drive(s: Option<&str>) -> bool {
    let b = s.unwrap_or("").as_bytes();
    b.len() >= 2
        && b[0].is_ascii_alphabetic()
        && b[1] == b':'
        && (b.len() == 2 || b[2] == b'/' || b[2] == b'\\')
}

/// Path of the shared library (or executable) this code was linked into.
#[cfg(unix)]
fn own_library() -> Option<PathBuf> {
    use std::ffi::{c_char, c_int, c_void, CStr};
    use std::os::unix::ffi::OsStrExt;
    #[repr(C)]
    struct DlInfo {
        dli_fname: *const c_char,
        dli_fbase: *mut c_void,
        dli_sname: *const c_char,
        dli_saddr: *mut c_void,
    }
    extern "C" {
        fn dladdr(addr: *const c_void, info: *mut DlInfo) -> c_int;
    }
    let mut info = DlInfo {
        dli_fname: std::ptr::null(),
        dli_fbase: std::ptr::null_mut(),
        dli_sname: std::ptr::null(),
        dli_saddr: std::ptr::null_mut(),
    };
    // Any function of this library names it; this one keeps the module self-contained.
    let addr = own_library as *const c_void;
    // SAFETY: dladdr only reads `addr` (code of this library) and fills `info`;
    // dli_fname, when set, is a NUL-terminated string owned by the loader that
    // lives as long as the library, and is copied before returning.
    let fname = unsafe {
        if dladdr(addr, &mut info) == 0 || info.dli_fname.is_null() {
            return None;
        }
        CStr::from_ptr(info.dli_fname).to_bytes().to_vec()
    };
    Some(PathBuf::from(std::ffi::OsStr::from_bytes(&fname)))
}

/// Path of the DLL (or executable) this code was linked into.
#[cfg(windows)]
fn own_library() -> Option<PathBuf> {
    use std::ffi::c_void;
    use std::os::windows::ffi::OsStringExt;
    const GET_MODULE_HANDLE_EX_FLAG_UNCHANGED_REFCOUNT: u32 = 0x2;
    const GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS: u32 = 0x4;
    #[link(name = "kernel32")]
    extern "system" {
        fn GetModuleHandleExW(flags: u32, name: *const u16, module: *mut *mut c_void) -> i32;
        fn GetModuleFileNameW(module: *mut c_void, name: *mut u16, size: u32) -> u32;
    }
    let mut module: *mut c_void = std::ptr::null_mut();
    // Any function of this DLL names it; this one keeps the module self-contained.
    let addr = own_library as *const u16;
    // SAFETY: with FROM_ADDRESS, `name` is an address inside a module (our code),
    // not a string; UNCHANGED_REFCOUNT takes no reference, so nothing must be
    // released. `module` is a valid out-pointer.
    let ok = unsafe {
        GetModuleHandleExW(
            GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS | GET_MODULE_HANDLE_EX_FLAG_UNCHANGED_REFCOUNT,
            addr,
            &mut module,
        )
    };
    if ok == 0 {
        return None;
    }
    // Grow the buffer until the name fits (a full buffer means truncated).
    let mut buf = vec![0u16; 260];
    while buf.len() <= 32_768 {
        let size = u32::try_from(buf.len()).ok()?;
        // SAFETY: `buf` has `size` writable u16s; the module handle stays valid
        // while this DLL is loaded, which it is while its code runs.
        let n = unsafe { GetModuleFileNameW(module, buf.as_mut_ptr(), size) } as usize;
        if n == 0 {
            return None;
        }
        if n < buf.len() {
            return Some(PathBuf::from(std::ffi::OsString::from_wide(&buf[..n])));
        }
        buf.resize(buf.len() * 2, 0);
    }
    None
}

/// `resources/` of the FMU this shared library was unpacked from
/// (`<fmu>/binaries/<platform>/<id>.so|dll` → `<fmu>/resources`).
fn own_resources() -> Option<PathBuf> {
    let lib = own_library()?;
    let lib = lib.canonicalize().unwrap_or(lib);
    Some(lib.parent()?.parent()?.parent()?.join("resources"))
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
        let p = |s: &str| uri_to_dir_for(s, false);
        assert_eq!(
            p("file:///a/b%20c/resources/").as_deref(),
            Some("/a/b c/resources")
        );
        assert_eq!(p("file:/a/b/resources").as_deref(), Some("/a/b/resources"));
        assert_eq!(p("file://localhost/a/r").as_deref(), Some("/a/r"));
        assert_eq!(p("/plain/path/").as_deref(), Some("/plain/path"));
        assert_eq!(p("file:///x%2").as_deref(), Some("/x%2"));
        assert_eq!(p("file:///").as_deref(), Some("/"));
        assert_eq!(p("http://host/x"), None);
        assert_eq!(p("file://otherhost/x"), None);
        // A drive letter means nothing special off Windows.
        assert_eq!(p("file:///C:/r/").as_deref(), Some("/C:/r"));
    }

    #[test]
    fn windows_uris() {
        let p = |s: &str| uri_to_dir_for(s, true);
        assert_eq!(
            p("file:///C:/dir/resources/").as_deref(),
            Some("C:/dir/resources")
        );
        assert_eq!(
            p("file:///Z:/work/my%20fmu/resources").as_deref(),
            Some("Z:/work/my fmu/resources")
        );
        assert_eq!(p("file:/C:/x/").as_deref(), Some("C:/x"));
        assert_eq!(p("file://localhost/d:/x").as_deref(), Some("d:/x"));
        assert_eq!(p("file:///C:/").as_deref(), Some("C:/"));
        assert_eq!(
            p("C:\\dir\\resources\\").as_deref(),
            Some("C:\\dir\\resources")
        );
        assert_eq!(p("file:///C%3A/x").as_deref(), Some("C:/x"));
        // Not a drive: a one-letter directory, or a colon later on.
        assert_eq!(p("file:///C/x").as_deref(), Some("/C/x"));
        assert_eq!(p("file:///CD:/x").as_deref(), Some("/CD:/x"));
    }

    #[test]
    fn own_library_is_this_binary() {
        // Linked into the test executable, the code's module is the executable.
        let me = std::env::current_exe().expect("current_exe");
        let found = own_library().expect("own_library");
        assert_eq!(
            found.canonicalize().expect("canonicalize found"),
            me.canonicalize().expect("canonicalize exe")
        );
    }
}
