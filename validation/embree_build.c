/* embree_build.c: Embree's BVH build timed from C, for the rays benchmark's build row
 * (validation/bench_rays.py compiles it, as C++, against the Embree 3 that Mitsuba's wheel ships with
 * its headers).  Times rtcCommitScene alone: the buffers are shared with the arrays read from the files
 * (no copy) and set up before the clock starts, as our build's row times the build of arrays already
 * in memory.  Embree's default build quality and its own thread pool (all cores).
 *
 *     embree_build VERTICES.f32 FACES.u32 REPS   ->  prints the fastest commit in seconds
 */
#include <embree3/rtcore.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

/* Mitsuba builds its Embree inside a C++ namespace (rtcore_config.h): compiled as C++ against it */
#ifdef RTC_NAMESPACE_USE
RTC_NAMESPACE_USE
#endif

static void *read_all(const char *path, long *bytes) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    *bytes = ftell(f);
    fseek(f, 0, SEEK_SET);
    void *data = malloc(*bytes > 0 ? (size_t)*bytes : 1);
    if (data && fread(data, 1, (size_t)*bytes, f) != (size_t)*bytes) {
        free(data);
        data = NULL;
    }
    fclose(f);
    return data;
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: %s VERTICES.f32 FACES.u32 REPS\n", argv[0]);
        return 2;
    }
    long vbytes = 0, fbytes = 0;
    float *v = (float *)read_all(argv[1], &vbytes);
    unsigned *f = (unsigned *)read_all(argv[2], &fbytes);
    int reps = atoi(argv[3]);
    if (!v || !f || vbytes % 12 || fbytes % 12 || reps < 1) {
        fprintf(stderr, "embree_build: cannot read %s / %s as float32 xyz / uint32 triples\n", argv[1], argv[2]);
        return 1;
    }
    /* Embree reads 16 bytes at the last vertex: pad the vertex buffer by one float */
    float *vp = (float *)realloc(v, (size_t)vbytes + 16);
    if (!vp) return 1;
    v = vp;
    RTCDevice dev = rtcNewDevice(NULL);
    if (!dev) return 1;
    double best = 1e300;
    for (int r = 0; r < reps + 1; ++r) { /* the first commit starts Embree's threads: not counted */
        RTCScene scene = rtcNewScene(dev);
        RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, v, 0, 12, (size_t)vbytes / 12);
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, f, 0, 12, (size_t)fbytes / 12);
        rtcCommitGeometry(g);
        rtcAttachGeometry(scene, g);
        rtcReleaseGeometry(g);
        double t0 = now();
        rtcCommitScene(scene);
        double t = now() - t0;
        if (rtcGetDeviceError(dev) != RTC_ERROR_NONE) {
            fprintf(stderr, "embree_build: Embree reported an error\n");
            return 1;
        }
        if (r > 0 && t < best) best = t;
        rtcReleaseScene(scene);
    }
    rtcReleaseDevice(dev);
    printf("%.9f\n", best);
    free(v);
    free(f);
    return 0;
}
