/* A small FMI 2.0 co-simulation master for comanip's controller and plant FMUs
 * (DESIGN §7), written against the official fmi2 headers (fmpy's c-code/). Built by
 * tests/test_platforms.py with gcc for Linux and with mingw-w64 for Windows (run
 * under wine there):
 *   gcc -std=c99 cosim_master.c -ldl -lm -o cosim_master
 *   x86_64-w64-mingw32-gcc -std=c99 -municode -static-libgcc cosim_master.c -o cosim_master.exe
 *
 * usage: cosim_master CONTROLLER_DIR PLANT_DIR STEP DURATION OUT.csv [null]
 *   *_DIR  an unpacked FMU (the master unpacks nothing)
 *   null   pass NULL as fmuResourceLocation: the FMUs then find resources/ from
 *          their own library's path
 *
 * Connects by name: every input of one FMU is the output of the same name of the
 * other (names and value references from a small parse of modelDescription.xml).
 * Runs t_k = k·STEP, k = 0..n, n = round(DURATION/STEP); at each t_k: plant outputs
 * → controller inputs, controller outputs → plant inputs, one CSV row (time, then
 * every output of the controller and of the plant, %.17g), then both do the step.
 * Any status above fmi2Warning ends the run with exit status 2. Messages of the FMUs go
 * to stderr: logging is on during fmi2Instantiate (which tells where the fleet file
 * was found) and switched off right after it. */
#define __USE_MINGW_ANSI_STDIO 1 /* C99 printf (%.17g) with mingw's msvcrt */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#ifdef _WIN32
#include <windows.h>
#define PLATFORM "win64"
#define SUFFIX ".dll"
#else
#include <dlfcn.h>
#include <limits.h>
#define PLATFORM "linux64"
#define SUFFIX ".so"
#endif

static void die(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fputs("cosim_master: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(2);
}

static void *xmalloc(size_t n) {
    void *p = calloc(1, n ? n : 1);
    if (!p) die("out of memory");
    return p;
}

static char *cat(const char *a, const char *b, const char *c) {
    char *s = xmalloc(strlen(a) + strlen(b) + strlen(c) + 1);
    strcpy(s, a);
    strcat(s, b);
    strcat(s, c);
    return s;
}

/* ---- the platform layer: UTF-8 paths in, native calls out ---- */

#ifdef _WIN32
static wchar_t *wide(const char *s) {
    int n = MultiByteToWideChar(CP_UTF8, 0, s, -1, NULL, 0);
    wchar_t *w = xmalloc(sizeof(wchar_t) * (size_t)(n > 0 ? n : 1));
    if (n <= 0 || !MultiByteToWideChar(CP_UTF8, 0, s, -1, w, n)) die("bad UTF-8: %s", s);
    return w;
}

static char *utf8(const wchar_t *w) {
    int n = WideCharToMultiByte(CP_UTF8, 0, w, -1, NULL, 0, NULL, NULL);
    char *s = xmalloc((size_t)(n > 0 ? n : 1));
    if (n <= 0 || !WideCharToMultiByte(CP_UTF8, 0, w, -1, s, n, NULL, NULL)) die("bad UTF-16");
    return s;
}

static FILE *open_file(const char *path, const char *mode) {
    return _wfopen(wide(path), mode[0] == 'r' ? L"rb" : L"wb");
}

static void *load_library(const char *path) {
    return (void *)LoadLibraryW(wide(path));
}

static void *symbol(void *lib, const char *name) {
    return (void *)GetProcAddress((HMODULE)lib, name);
}

/* The absolute path of `dir` with forward slashes (C:/…). */
static char *absolute(const char *dir) {
    wchar_t *w = wide(dir);
    DWORD n = GetFullPathNameW(w, 0, NULL, NULL);
    wchar_t *full = xmalloc(sizeof(wchar_t) * (n + 1));
    if (n == 0 || GetFullPathNameW(w, n + 1, full, NULL) == 0) die("no full path for %s", dir);
    char *s = utf8(full);
    for (char *p = s; *p; p++)
        if (*p == '\\') *p = '/';
    return s;
}
#else
static FILE *open_file(const char *path, const char *mode) {
    return fopen(path, mode[0] == 'r' ? "rb" : "wb");
}

static void *load_library(const char *path) {
    return dlopen(path, RTLD_NOW | RTLD_LOCAL);
}

static void *symbol(void *lib, const char *name) {
    return dlsym(lib, name);
}

static char *absolute(const char *dir) {
    char buf[PATH_MAX];
    if (!realpath(dir, buf)) die("no absolute path for %s", dir);
    return cat(buf, "", "");
}
#endif

/* file:///abs/dir/resources/ (file:///C:/dir/resources/ on Windows), percent-encoded. */
static char *resource_uri(const char *dir) {
    char *abs = absolute(dir);
    char *out = xmalloc(3 * strlen(abs) + 32), *o = out;
    o += sprintf(o, "file://%s", abs[0] == '/' ? "" : "/");
    for (const unsigned char *p = (const unsigned char *)abs; *p; p++) {
        if ((*p >= 'A' && *p <= 'Z') || (*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') ||
            strchr("-._~/:", *p))
            *o++ = (char)*p;
        else
            o += sprintf(o, "%%%02X", *p);
    }
    strcpy(o, "/resources/");
    free(abs);
    return out;
}

static char *read_file(const char *path) {
    FILE *f = open_file(path, "r");
    if (!f) die("cannot open %s", path);
    size_t cap = 1 << 16, len = 0;
    char *buf = xmalloc(cap);
    size_t got;
    while ((got = fread(buf + len, 1, cap - len - 1, f)) > 0) {
        len += got;
        if (cap - len - 1 == 0) {
            cap *= 2;
            buf = realloc(buf, cap);
            if (!buf) die("out of memory");
        }
    }
    fclose(f);
    buf[len] = 0;
    return buf;
}

/* ---- a small parse of modelDescription.xml ---- */

/* The value of attribute `name` in the tag [tag, end), XML entities decoded, or NULL. */
static char *attribute(const char *tag, const char *end, const char *name) {
    size_t n = strlen(name);
    for (const char *p = tag + 1; p + n + 2 < end; p++) {
        if ((p[-1] == ' ' || p[-1] == '\n' || p[-1] == '\t') && !strncmp(p, name, n) &&
            p[n] == '=' && p[n + 1] == '"') {
            const char *v = p + n + 2, *q = memchr(v, '"', (size_t)(end - v));
            if (!q) return NULL;
            char *s = xmalloc((size_t)(q - v) + 1), *o = s;
            static const char *ent[][2] = {
                {"&amp;", "&"}, {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&apos;", "'"}};
            while (v < q) {
                size_t k = 0;
                for (; k < 5; k++)
                    if (!strncmp(v, ent[k][0], strlen(ent[k][0]))) break;
                if (k < 5) {
                    *o++ = ent[k][1][0];
                    v += strlen(ent[k][0]);
                } else {
                    *o++ = *v++;
                }
            }
            return s;
        }
    }
    return NULL;
}

/* The tag starting at the first `<open` after `from` (`*end` set past its '>'), or NULL. */
static const char *find_tag(const char *from, const char *open, const char **end) {
    const char *t = strstr(from, open);
    if (!t) return NULL;
    *end = strchr(t, '>');
    if (!*end) die("unterminated tag %s", open);
    return t;
}

typedef struct {
    char *name;
    fmi2ValueReference vr;
    int output; /* 1 output, 0 input */
    int integer; /* an fmi2Integer output (status flags); otherwise fmi2Real */
} Var;

typedef struct {
    const char *label;
    char *dir, *id, *guid;
    Var *vars; /* inputs (Real) and outputs (Real or Integer) */
    size_t n;
    void *lib;
    fmi2Component c;
    fmi2InstantiateTYPE *instantiate;
    fmi2SetDebugLoggingTYPE *set_logging;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2GetRealTYPE *get_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2SetRealTYPE *set_real;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;
} Fmu;

static void parse(Fmu *f) {
    char *path = cat(f->dir, "/modelDescription.xml", "");
    char *xml = read_file(path);
    const char *end, *t = find_tag(xml, "<fmiModelDescription", &end);
    if (!t || !(f->guid = attribute(t, end, "guid"))) die("%s: no guid", path);
    t = find_tag(xml, "<CoSimulation", &end);
    if (!t || !(f->id = attribute(t, end, "modelIdentifier"))) die("%s: no CoSimulation", path);
    f->vars = xmalloc(sizeof(Var) * (strlen(xml) / 32 + 1));
    for (const char *p = xml; (t = find_tag(p, "<ScalarVariable", &end)) != NULL; p = end) {
        char *name = attribute(t, end, "name"), *vr = attribute(t, end, "valueReference");
        char *causality = attribute(t, end, "causality");
        if (!name || !vr) die("%s: ScalarVariable without name or valueReference", path);
        int in = causality && !strcmp(causality, "input");
        int out = causality && !strcmp(causality, "output");
        const char *type = end + 1;
        type += strspn(type, " \t\r\n");
        int integer = out && !strncmp(type, "<Integer", 8);
        if ((in || out) && !integer && strncmp(type, "<Real", 5))
            die("%s: %s is neither Real nor an Integer output", path, name);
        if (in || out) {
            f->vars[f->n].integer = integer;
            f->vars[f->n].name = name;
            f->vars[f->n].vr = (fmi2ValueReference)strtoul(vr, NULL, 10);
            f->vars[f->n].output = out;
            f->n++;
        } else {
            free(name);
        }
        free(vr);
        free(causality);
    }
    free(xml);
    free(path);
}

/* ---- running ---- */

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list ap;
    (void)env;
    va_start(ap, message);
    fprintf(stderr, "[%s %s status %d] ", instance ? instance : "?", category ? category : "",
            (int)status);
    vfprintf(stderr, message, ap);
    fputc('\n', stderr);
    va_end(ap);
}

static void check(fmi2Status s, const Fmu *f, const char *what) {
    if (s > fmi2Warning) die("%s: %s returned status %d", f->label, what, (int)s);
}

static void *need(const Fmu *f, const char *name) {
    void *p = symbol(f->lib, name);
    if (!p) die("%s: %s not exported", f->label, name);
    return p;
}

static void load(Fmu *f, int null_resources) {
    /* The FMU may keep the pointer: static, filled at run time (imported addresses). */
    static fmi2CallbackFunctions cb;
    cb.logger = logger;
    cb.allocateMemory = calloc;
    cb.freeMemory = free;
    parse(f);
    char *lib = cat(f->dir, "/binaries/" PLATFORM "/", f->id);
    char *file = cat(lib, SUFFIX, "");
#ifdef _WIN32
    for (char *p = file; *p; p++)
        if (*p == '/') *p = '\\';
#endif
    if (!(f->lib = load_library(file))) die("%s: cannot load %s", f->label, file);
    f->instantiate = (fmi2InstantiateTYPE *)need(f, "fmi2Instantiate");
    f->set_logging = (fmi2SetDebugLoggingTYPE *)need(f, "fmi2SetDebugLogging");
    f->setup = (fmi2SetupExperimentTYPE *)need(f, "fmi2SetupExperiment");
    f->enter_init = (fmi2EnterInitializationModeTYPE *)need(f, "fmi2EnterInitializationMode");
    f->exit_init = (fmi2ExitInitializationModeTYPE *)need(f, "fmi2ExitInitializationMode");
    f->get_real = (fmi2GetRealTYPE *)need(f, "fmi2GetReal");
    f->get_integer = (fmi2GetIntegerTYPE *)need(f, "fmi2GetInteger");
    f->set_real = (fmi2SetRealTYPE *)need(f, "fmi2SetReal");
    f->do_step = (fmi2DoStepTYPE *)need(f, "fmi2DoStep");
    f->terminate = (fmi2TerminateTYPE *)need(f, "fmi2Terminate");
    f->free_instance = (fmi2FreeInstanceTYPE *)need(f, "fmi2FreeInstance");
    char *uri = null_resources ? NULL : resource_uri(f->dir);
    f->c = f->instantiate(f->label, fmi2CoSimulation, f->guid, uri, &cb, fmi2False, fmi2True);
    if (!f->c) die("%s: fmi2Instantiate failed (resources %s)", f->label, uri ? uri : "NULL");
    check(f->set_logging(f->c, fmi2False, 0, NULL), f, "fmi2SetDebugLogging");
    check(f->setup(f->c, fmi2False, 0.0, 0.0, fmi2False, 0.0), f, "fmi2SetupExperiment");
    check(f->enter_init(f->c), f, "fmi2EnterInitializationMode");
    check(f->exit_init(f->c), f, "fmi2ExitInitializationMode");
    free(uri);
    free(file);
    free(lib);
}

/* Value references of `to`'s inputs and of the outputs of `from` with the same names. */
typedef struct {
    fmi2ValueReference *src, *dst;
    double *buf;
    size_t n;
} Link;

static Link connect_by_name(const Fmu *from, const Fmu *to) {
    Link l = {xmalloc(sizeof(fmi2ValueReference) * (to->n + 1)),
              xmalloc(sizeof(fmi2ValueReference) * (to->n + 1)),
              xmalloc(sizeof(double) * (to->n + 1)), 0};
    for (size_t i = 0; i < to->n; i++) {
        if (to->vars[i].output) continue;
        size_t j = 0;
        while (j < from->n && !(from->vars[j].output && !strcmp(from->vars[j].name, to->vars[i].name)))
            j++;
        if (j == from->n) die("%s input %s: no %s output of that name", to->label,
                              to->vars[i].name, from->label);
        l.src[l.n] = from->vars[j].vr;
        l.dst[l.n] = to->vars[i].vr;
        l.n++;
    }
    return l;
}

static void exchange(const Link *l, const Fmu *from, const Fmu *to) {
    check(from->get_real(from->c, l->src, l->n, l->buf), from, "fmi2GetReal");
    check(to->set_real(to->c, l->dst, l->n, l->buf), to, "fmi2SetReal");
}

/* Writes the values of every output of `f` to `out`, each preceded by a comma. */
static void row(FILE *out, const Fmu *f) {
    for (size_t i = 0; i < f->n; i++) {
        if (!f->vars[i].output) continue;
        if (f->vars[i].integer) {
            fmi2Integer k;
            check(f->get_integer(f->c, &f->vars[i].vr, 1, &k), f, "fmi2GetInteger");
            fprintf(out, ",%d", (int)k);
            continue;
        }
        double v;
        check(f->get_real(f->c, &f->vars[i].vr, 1, &v), f, "fmi2GetReal");
        fprintf(out, ",%.17g", v);
    }
}

static void header(FILE *out, const Fmu *f) {
    for (size_t i = 0; i < f->n; i++)
        if (f->vars[i].output) fprintf(out, ",%s.%s", f->label, f->vars[i].name);
}

static int run(int argc, char **argv) {
    if (argc != 6 && !(argc == 7 && !strcmp(argv[6], "null"))) {
        fprintf(stderr, "usage: cosim_master CONTROLLER_DIR PLANT_DIR STEP DURATION OUT.csv [null]\n");
        return 1;
    }
    double step = atof(argv[3]), duration = atof(argv[4]);
    if (!(step > 0) || !(duration >= 0)) die("bad STEP %s or DURATION %s", argv[3], argv[4]);
    Fmu c = {0}, p = {0};
    c.label = "controller";
    c.dir = argv[1];
    p.label = "plant";
    p.dir = argv[2];
    load(&c, argc == 7);
    load(&p, argc == 7);
    Link to_c = connect_by_name(&p, &c), to_p = connect_by_name(&c, &p);
    FILE *out = open_file(argv[5], "w");
    if (!out) die("cannot write %s", argv[5]);
    fputs("time", out);
    header(out, &c);
    header(out, &p);
    fputc('\n', out);
    long n = lround(duration / step);
    for (long k = 0; k <= n; k++) {
        double t = (double)k * step;
        exchange(&to_c, &p, &c);
        exchange(&to_p, &c, &p);
        fprintf(out, "%.17g", t);
        row(out, &c);
        row(out, &p);
        fputc('\n', out);
        if (k == n) break;
        check(c.do_step(c.c, t, step, fmi2True), &c, "fmi2DoStep");
        check(p.do_step(p.c, t, step, fmi2True), &p, "fmi2DoStep");
    }
    if (fclose(out)) die("cannot write %s", argv[5]);
    Fmu *both[2] = {&c, &p};
    for (int i = 0; i < 2; i++) {
        check(both[i]->terminate(both[i]->c), both[i], "fmi2Terminate");
        both[i]->free_instance(both[i]->c);
    }
    printf("cosim_master: %ld steps, %zu + %zu connections\n", n, to_c.n, to_p.n);
    return 0;
}

#ifdef _WIN32
int wmain(int argc, wchar_t **wargv) {
    char **argv = xmalloc(sizeof(char *) * (size_t)(argc + 1));
    for (int i = 0; i < argc; i++) argv[i] = utf8(wargv[i]);
    return run(argc, argv);
}
#else
int main(int argc, char **argv) {
    return run(argc, argv);
}
#endif
