/* alloc.c: see alloc.h. */
#include "alloc.h"

#include <stdlib.h>

#if defined(_WIN32)
#include <malloc.h>
void *tr_alloc_large(size_t bytes) { return _aligned_malloc(bytes > 0 ? bytes : 1, 64); }
void tr_free_large(void *p) { _aligned_free(p); }
#else
#if defined(__linux__)
#include <sys/mman.h>
#endif
#define TR_HUGE_PAGE ((size_t)2 << 20)

void *tr_alloc_large(size_t bytes) {
    void *p = NULL;
    if (bytes == 0) bytes = 1;
    size_t align = bytes >= TR_HUGE_PAGE ? TR_HUGE_PAGE : 64;
    if (posix_memalign(&p, align, bytes) != 0) return NULL;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (align == TR_HUGE_PAGE) (void)madvise(p, bytes, MADV_HUGEPAGE); /* a hint: refused is fine */
#endif
    return p;
}

void tr_free_large(void *p) { free(p); }
#endif
