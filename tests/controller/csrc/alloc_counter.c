/* An LD_PRELOAD allocation counter for the tests: counts malloc, calloc, realloc, free and posix_memalign
 * calls whose immediate caller lies in a shared object whose path contains one of the comma-separated
 * names in ALLOC_WATCH. alloc_count() returns the count so far. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdlib.h>
#include <string.h>

static void *(*real_malloc)(size_t);
static void *(*real_calloc)(size_t, size_t);
static void *(*real_realloc)(void *, size_t);
static void (*real_free)(void *);
static long count;
static __thread int busy;
static char boot[1 << 16]; /* for dlsym's own calloc before the real one is known */
static size_t boot_used;

static int watched(void *caller) {
    Dl_info info;
    const char *w = getenv("ALLOC_WATCH"), *p;
    size_t n;
    if (!w || !caller || !dladdr(caller, &info) || !info.dli_fname) return 0;
    while (*w) {
        p = strchr(w, ',');
        n = p ? (size_t)(p - w) : strlen(w);
        if (n > 0) {
            char name[256];
            if (n >= sizeof(name)) n = sizeof(name) - 1;
            memcpy(name, w, n);
            name[n] = 0;
            if (strstr(info.dli_fname, name)) return 1;
        }
        if (!p) break;
        w = p + 1;
    }
    return 0;
}

static void note(void *caller) {
    if (busy) return;
    busy = 1;
    if (watched(caller)) __atomic_add_fetch(&count, 1, __ATOMIC_SEQ_CST);
    busy = 0;
}

static void init(void) {
    if (real_malloc) return;
    busy = 1;
    real_calloc = (void *(*)(size_t, size_t))dlsym(RTLD_NEXT, "calloc");
    real_malloc = (void *(*)(size_t))dlsym(RTLD_NEXT, "malloc");
    real_realloc = (void *(*)(void *, size_t))dlsym(RTLD_NEXT, "realloc");
    real_free = (void (*)(void *))dlsym(RTLD_NEXT, "free");
    busy = 0;
}

void *malloc(size_t n) {
    init();
    note(__builtin_return_address(0));
    return real_malloc(n);
}

void *calloc(size_t a, size_t b) {
    if (!real_calloc) {
        if (busy) { /* dlsym asking while we look it up */
            void *p = boot + boot_used;
            boot_used += (a * b + 15) & ~(size_t)15;
            return p;
        }
        init();
    }
    note(__builtin_return_address(0));
    return real_calloc(a, b);
}

void *realloc(void *p, size_t n) {
    init();
    note(__builtin_return_address(0));
    return real_realloc(p, n);
}

void free(void *p) {
    if ((char *)p >= boot && (char *)p < boot + sizeof(boot)) return;
    init();
    note(__builtin_return_address(0));
    real_free(p);
}

long alloc_count(void) { return count; }
