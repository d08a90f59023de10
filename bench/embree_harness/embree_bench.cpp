// SPDX-License-Identifier: GPL-3.0-or-later
// Embree's own single-ray C API (rtcIntersect1 / rtcOccluded1) on the benchmark's rays.
//
//   embree_bench DIR intersect|occluded THREADS RUNS ROBUST
//
// DIR holds V.f32 (n*3), T.i32 (m*3), O.f32, D.f32 (r*3), tmin.f32, tmax.f32 (r).
// Writes DIR/embree_t.f32 + embree_prim.i32, or DIR/embree_occ.u8, from the last run, and
// prints one JSON line: build seconds, every run's seconds, the median, Mrays/s.
#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>
#include <time.h>

#include "rayio.h"

using Clock = std::chrono::steady_clock;

// CPU time of the calling thread: what a 1-thread run really spent while other jobs share
// the machine (wall time is reported too).
static double thread_cpu() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Job {
  RTCScene scene;
  const float *O, *D, *tmin, *tmax;
  float* t;
  int* prim;
  unsigned char* occ;
  size_t n;
  std::atomic<size_t> next{0};
};

static const size_t CHUNK = 1024;  // rays per work item: small enough to balance two threads

// Ray i of the job, as both queries take it.
static void fill_ray(RTCRay& r, const Job* job, size_t i) {
  r.org_x = job->O[3 * i]; r.org_y = job->O[3 * i + 1]; r.org_z = job->O[3 * i + 2];
  r.dir_x = job->D[3 * i]; r.dir_y = job->D[3 * i + 1]; r.dir_z = job->D[3 * i + 2];
  r.tnear = job->tmin[i];
  r.tfar = job->tmax[i];
  r.mask = 0xFFFFFFFFu;
  r.flags = 0;
  r.time = 0.f;
}

// Runs body(i) for every ray, claiming chunks of CHUNK rays from the job's shared counter.
template <class Body>
static void for_each_ray(Job* job, Body body) {
  for (;;) {
    size_t begin = job->next.fetch_add(CHUNK);
    if (begin >= job->n) return;
    size_t end = std::min(job->n, begin + CHUNK);
    for (size_t i = begin; i < end; ++i) body(i);
  }
}

static void intersect_worker(Job* job) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  for_each_ray(job, [&](size_t i) {
    RTCRayHit rh;
    fill_ray(rh.ray, job, i);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(job->scene, &ctx, &rh);
    bool hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    job->t[i] = hit ? rh.ray.tfar : INFINITY;
    job->prim[i] = hit ? (int)rh.hit.primID : -1;
  });
}

static void occluded_worker(Job* job) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  for_each_ray(job, [&](size_t i) {
    RTCRay r;
    fill_ray(r, job, i);
    rtcOccluded1(job->scene, &ctx, &r);
    job->occ[i] = r.tfar == -INFINITY ? 1 : 0;
  });
}

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: %s DIR intersect|occluded THREADS RUNS ROBUST\n", argv[0]);
    return 2;
  }
  std::string dir = argv[1], query = argv[2];
  int threads = std::atoi(argv[3]), runs = std::max(1, std::atoi(argv[4])), robust = std::atoi(argv[5]);
  if (query != "intersect" && query != "occluded") {
    std::fprintf(stderr, "query must be intersect or occluded, got %s\n", query.c_str());
    return 2;
  }
  if (threads < 1) threads = (int)std::max(1u, std::thread::hardware_concurrency());
  const RayFolder folder = read_ray_folder(dir);
  const auto &V = folder.V, &O = folder.O, &D = folder.D, &tmin = folder.tmin, &tmax = folder.tmax;
  const auto& T = folder.T;
  size_t nv = V.size() / 3, nt = T.size() / 3, n = O.size() / 3;
  if (D.size() != O.size() || tmin.size() != n || tmax.size() != n) {
    std::fprintf(stderr, "ray arrays disagree in length\n");
    return 2;
  }

  // The build uses Embree's own thread pool with the same thread count as the queries.
  std::string config = "threads=" + std::to_string(threads);
  RTCDevice device = rtcNewDevice(config.c_str());
  if (!device) {
    std::fprintf(stderr, "rtcNewDevice failed: %d\n", (int)rtcGetDeviceError(nullptr));
    return 1;
  }
  auto b0 = Clock::now();
  RTCScene scene = rtcNewScene(device);
  if (robust) rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Embree's own buffers are padded as its SIMD loads need; shared numpy memory would not be.
  float* vb = (float*)rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, nv);
  unsigned* ib = (unsigned*)rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, nt);
  std::memcpy(vb, V.data(), V.size() * sizeof(float));
  std::memcpy(ib, T.data(), T.size() * sizeof(int));
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);
  double build = std::chrono::duration<double>(Clock::now() - b0).count();
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) {
    std::fprintf(stderr, "embree build failed\n");
    return 1;
  }

  std::vector<float> t(n);
  std::vector<int> prim(n);
  std::vector<unsigned char> occ(n);
  std::vector<double> times, cpu_times;
  for (int r = 0; r <= runs; ++r) {  // run 0 is the warm-up
    Job job;
    job.scene = scene; job.O = O.data(); job.D = D.data(); job.tmin = tmin.data(); job.tmax = tmax.data();
    job.t = t.data(); job.prim = prim.data(); job.occ = occ.data(); job.n = n;
    auto fn = query == "intersect" ? intersect_worker : occluded_worker;
    auto q0 = Clock::now();
    double c0 = thread_cpu();
    if (threads == 1) {
      fn(&job);
    } else {
      std::vector<std::thread> pool;
      for (int k = 0; k < threads; ++k) pool.emplace_back(fn, &job);
      for (auto& th : pool) th.join();
    }
    double s = std::chrono::duration<double>(Clock::now() - q0).count();
    double c = thread_cpu() - c0;
    if (r > 0) {
      times.push_back(s);
      cpu_times.push_back(c);
    }
  }
  std::vector<double> sorted = times;
  std::sort(sorted.begin(), sorted.end());
  double median = sorted[sorted.size() / 2];
  std::sort(cpu_times.begin(), cpu_times.end());
  double cpu_median = cpu_times[cpu_times.size() / 2];
  if (query == "intersect") {
    write_array(dir + "/embree_t.f32", t);
    write_array(dir + "/embree_prim.i32", prim);
  } else {
    write_array(dir + "/embree_occ.u8", occ);
  }
  // with threads > 1 the calling thread only waits: its CPU time means nothing
  if (threads > 1) cpu_median = median;
  std::printf("{\"version\": \"%s\", \"threads\": %d, \"build_s\": %.6f, \"median_s\": %.6f, \"mrays\": %.4f, "
              "\"cpu_median_s\": %.6f, \"mrays_cpu\": %.4f, \"times\": [",
              RTC_VERSION_STRING, threads, build, median, n / median / 1e6, cpu_median, n / cpu_median / 1e6);
  for (size_t i = 0; i < times.size(); ++i) std::printf("%s%.6f", i ? ", " : "", times[i]);
  std::printf("]}\n");
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
  return 0;
}
