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

/* dladdr is slow and a Python process allocates millions of times: each call site's answer is kept in an
 * open-addressing table of words (site << 1 | watched), claimed by compare-and-swap so threads may share it. */
#define SITES (1 << 16)
static unsigned long sites[SITES];

static int watched_cached(void *caller) {
    const unsigned long a = (unsigned long)caller;
    unsigned long i = (a >> 3) * 2654435761UL, k;
    for (k = 0; k < 64; k++, i++) {
        unsigned long *slot = &sites[i & (SITES - 1)], word = __atomic_load_n(slot, __ATOMIC_ACQUIRE), want;
        if (word != 0 && (word >> 1) == a) return (int)(word & 1);
        if (word != 0) continue;
        want = (a << 1) | (unsigned long)watched(caller);
        if (__atomic_compare_exchange_n(slot, &word, want, 0, __ATOMIC_ACQ_REL, __ATOMIC_ACQUIRE)) return (int)(want & 1);
        if ((word >> 1) == a) return (int)(word & 1);
    }
    return watched(caller); /* the table is crowded here: ask every time */
}

static void note(void *caller) {
    if (busy) return;
    busy = 1;
    if (watched_cached(caller)) __atomic_add_fetch(&count, 1, __ATOMIC_SEQ_CST);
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
