/* The counter's positive control: a library that allocates. */
#include <stdlib.h>

int probe_allocates(int n) {
    int i, s = 0;
    for (i = 0; i < n; i++) {
        char *p = malloc(64);
        if (p) s++;
        free(p);
    }
    return s;
}
