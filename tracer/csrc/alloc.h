/* alloc.h: memory for the large arrays a ray walk reads at random (BVH nodes,
 * faces, vertices, the world mesh's triangles).
 *
 * A 1M-triangle mesh holds about 78 MB of them.  On 4 KiB pages a random ray's
 * walk touches a new page at almost every node and leaf, more pages than the
 * TLB holds, so its loads wait on page walks as well as on the caches.
 * tr_alloc_large aligns an array of 2 MiB or more to 2 MiB and asks Linux for
 * transparent huge pages there (madvise; where the system runs them in
 * "madvise" mode nothing else gives them to us); smaller arrays are aligned to
 * a cache line.  The hint changes where the bytes live, never what they hold.
 * Free with tr_free_large. */
#ifndef TR_ALLOC_H
#define TR_ALLOC_H

#include <stddef.h>

void *tr_alloc_large(size_t bytes); /* NULL when out of memory; bytes 0 allocates one byte */
void tr_free_large(void *p);

#endif
