/* small_alloc_guard.so: an LD_PRELOAD debugging aid for issue 18's heap corruption (docs/snapshot_stress.md).
 *
 * Every small allocation (malloc/calloc/realloc of at most ILG_GUARD_MAX bytes, default 24) and every aligned one
 * (posix_memalign/memalign/aligned_alloc of at most ILG_GUARD_ALIGNED_MAX bytes, default 64 MiB: Mesa's pixel
 * buffers) whose caller lies in a library whose path contains ILG_GUARD_LIB (default "swrast_dri") is placed at the
 * end of pages of its own, with a PROT_NONE page after it (electric-fence style): a write past its end faults at once,
 * on the writer's stack (the core names it). A freed allocation's page becomes PROT_NONE and is never reused, so a
 * write after free faults too. The bytes between the requested size and the 16-byte rounded size are a canary checked
 * at free. Everything else goes to glibc. The start of the first page of each guarded block holds the caller, the size
 * and (ILG_GUARD_BT=1) a backtrace of the allocation (struct Meta), for gdb.
 *
 * Built by scripts/snapshot_stress.sh when ILG_GUARD=1 (cc -shared -fPIC -O2 -o ... small_alloc_guard.c -ldl). */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <execinfo.h>
#include <link.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

extern void* __libc_malloc(size_t);
extern void* __libc_calloc(size_t, size_t);
extern void* __libc_realloc(void*, size_t);
extern void __libc_free(void*);
extern void* __libc_memalign(size_t, size_t);

#define PAGE 4096UL
#define POOL_BYTES (64UL << 30) /* virtual, never committed beyond the pages in use */
#define CANARY 0xa5
#define MAGIC 0x6775617264ULL

struct Meta {
  uint64_t magic;
  uint64_t size;
  uint64_t pages;
  uint64_t rounded;
  void* caller;
  uint64_t serial;
  void* bt[12];
};

static char* pool;
static atomic_size_t next_slot, next_offset;
static atomic_uintptr_t lib_lo, lib_hi;
static size_t max_size = 24;
static size_t max_aligned = 64UL << 20;
static int want_bt;
static int init_state; /* 0 none, 1 in progress, 2 done */
static __thread int in_guard;
static atomic_ulong serial;

static void init(void) {
  if (init_state != 0) return;
  init_state = 1;
  const char* m = getenv("ILG_GUARD_MAX");
  if (m != NULL) max_size = (size_t)strtoul(m, NULL, 10);
  const char* a = getenv("ILG_GUARD_ALIGNED_MAX");
  if (a != NULL) max_aligned = (size_t)strtoul(a, NULL, 10);
  want_bt = getenv("ILG_GUARD_BT") != NULL;
  void* p = mmap(NULL, POOL_BYTES, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (p != MAP_FAILED) pool = p;
  init_state = 2;
}

static int find_lib(struct dl_phdr_info* info, size_t size, void* data) {
  (void)size;
  const char* want = data;
  if (info->dlpi_name == NULL || strstr(info->dlpi_name, want) == NULL) return 0;
  uintptr_t lo = UINTPTR_MAX, hi = 0;
  for (int i = 0; i < info->dlpi_phnum; ++i) {
    const ElfW(Phdr)* ph = &info->dlpi_phdr[i];
    if (ph->p_type != PT_LOAD || !(ph->p_flags & PF_X)) continue;
    uintptr_t a = info->dlpi_addr + ph->p_vaddr;
    if (a < lo) lo = a;
    if (a + ph->p_memsz > hi) hi = a + ph->p_memsz;
  }
  if (hi > lo) {
    atomic_store(&lib_lo, lo);
    atomic_store(&lib_hi, hi);
    char msg[256];
    int n = snprintf(msg, sizeof(msg),
                     "small_alloc_guard: guarding allocations <= %zu bytes (aligned: <= %zu) from %s [%#lx, %#lx)\n",
                     max_size, max_aligned, info->dlpi_name, (unsigned long)lo, (unsigned long)hi);
    if (n > 0) write(2, msg, (size_t)n);
  }
  return 1;
}

/* The library is dlopened by libGLX_mesa: look it up after every dlopen. */
void* dlopen(const char* file, int flags) {
  static void* (*real)(const char*, int);
  if (real == NULL) real = (void* (*)(const char*, int))dlsym(RTLD_NEXT, "dlopen");
  void* h = real(file, flags);
  if (h != NULL && atomic_load(&lib_hi) == 0) {
    if (init_state == 0) init();
    const char* want = getenv("ILG_GUARD_LIB");
    dl_iterate_phdr(find_lib, (void*)(want != NULL ? want : "swrast_dri"));
  }
  return h;
}

static int is_guarded(const void* p) {
  return pool != NULL && (const char*)p >= pool && (const char*)p < pool + POOL_BYTES;
}

static int wants_limit(size_t size, size_t limit, void* caller) {
  if (size == 0 || size > limit || in_guard) return 0;
  uintptr_t c = (uintptr_t)caller;
  return c >= atomic_load(&lib_lo) && c < atomic_load(&lib_hi);
}
static int wants(size_t size, void* caller) { return wants_limit(size, max_size, caller); }
/* Aligned allocations are Mesa's pixel buffers (align_malloc: texture, render target and back buffer data). */
static int wants_aligned(size_t size, void* caller) { return wants_limit(size, max_aligned, caller); }

static void* guarded_alloc_aligned(size_t size, size_t align, void* caller) {
  if (init_state != 2) init();
  if (pool == NULL) return NULL;
  if (align < 16) align = 16;
  if (align > PAGE) return NULL;
  size_t rounded = (size + align - 1) & ~(align - 1);
  /* The metadata page-aligned before the block, the block flush with the end of its pages, one PROT_NONE page after. */
  size_t pages = (rounded + sizeof(struct Meta) + PAGE - 1) / PAGE;
  size_t bytes = (pages + 1) * PAGE;
  size_t off = atomic_fetch_add(&next_offset, bytes);
  if (off + bytes > POOL_BYTES) return NULL;
  atomic_fetch_add(&next_slot, 1);
  char* base = pool + off;
  if (mprotect(base, pages * PAGE, PROT_READ | PROT_WRITE) != 0) return NULL;
  char* user = base + pages * PAGE - rounded;
  char* page = base; /* the metadata: at the start of the run */
  memset(user + size, CANARY, rounded - size);
  struct Meta* meta = (struct Meta*)page;
  meta->magic = MAGIC;
  meta->size = size;
  meta->pages = pages;
  meta->rounded = rounded;
  meta->caller = caller;
  meta->serial = atomic_fetch_add(&serial, 1);
  if (want_bt) {
    in_guard = 1;
    backtrace(meta->bt, 12);
    in_guard = 0;
  }
  return user;
}

static void* guarded_alloc(size_t size, void* caller) { return guarded_alloc_aligned(size, 16, caller); }

/* The block's metadata: at the start of the first page of its run (the run starts at a slot boundary, found by
 * walking back from the block's page to the page that holds the magic). */
static struct Meta* meta_of(const void* p) {
  char* page = (char*)((uintptr_t)p & ~(PAGE - 1));
  for (;;) {
    struct Meta* m = (struct Meta*)page;
    if (m->magic == MAGIC && (char*)p == page + m->pages * PAGE - m->rounded) return m;
    page -= PAGE;
  }
}

static void guarded_free(void* p) {
  struct Meta* meta = meta_of(p);
  char* page = (char*)meta;
  size_t rounded = meta->rounded;
  const unsigned char* c = (const unsigned char*)p + meta->size;
  for (size_t k = meta->size; k < rounded; ++k, ++c) {
    if (*c != CANARY) {
      char msg[200];
      int n = snprintf(msg, sizeof(msg),
                       "small_alloc_guard: %zu-byte block %p (allocated from %p) written past its end at byte %zu\n",
                       (size_t)meta->size, p, meta->caller, k);
      if (n > 0) write(2, msg, (size_t)n);
      abort();
    }
  }
  /* Never reused: a later write faults. The pages go back to the system, the metadata with them (a fault's
   * address tells the block). */
  size_t len = meta->pages * PAGE;
  madvise(page, len, MADV_DONTNEED);
  mprotect(page, len, PROT_NONE);
}

void* malloc(size_t size) {
  void* caller = __builtin_return_address(0);
  if (wants(size, caller)) {
    void* p = guarded_alloc(size, caller);
    if (p != NULL) return p;
  }
  return __libc_malloc(size);
}

void* calloc(size_t n, size_t size) {
  void* caller = __builtin_return_address(0);
  if (size != 0 && n <= max_size / size && wants(n * size, caller)) {
    void* p = guarded_alloc(n * size, caller);
    if (p != NULL) {
      memset(p, 0, n * size);
      return p;
    }
  }
  return __libc_calloc(n, size);
}

void free(void* p) {
  if (p == NULL) return;
  if (is_guarded(p)) {
    guarded_free(p);
    return;
  }
  __libc_free(p);
}

void* realloc(void* p, size_t size) {
  void* caller = __builtin_return_address(0);
  if (p == NULL) {
    if (wants(size, caller)) {
      void* q = guarded_alloc(size, caller);
      if (q != NULL) return q;
    }
    return __libc_malloc(size);
  }
  if (!is_guarded(p)) return __libc_realloc(p, size);
  size_t old = meta_of(p)->size;
  void* q = NULL;
  if (wants(size, caller)) q = guarded_alloc(size, caller);
  if (q == NULL) q = __libc_malloc(size);
  if (q == NULL) return NULL;
  memcpy(q, p, old < size ? old : size);
  guarded_free(p);
  return q;
}

static void* aligned_from(size_t align, size_t size, void* caller) {
  if (wants_aligned(size, caller)) {
    void* p = guarded_alloc_aligned(size, align, caller);
    if (p != NULL) return p;
  }
  return __libc_memalign(align, size);
}

int posix_memalign(void** out, size_t align, size_t size) {
  void* p = aligned_from(align, size, __builtin_return_address(0));
  if (p == NULL) return 12; /* ENOMEM */
  *out = p;
  return 0;
}

void* aligned_alloc(size_t align, size_t size) { return aligned_from(align, size, __builtin_return_address(0)); }

void* memalign(size_t align, size_t size) { return aligned_from(align, size, __builtin_return_address(0)); }

size_t malloc_usable_size(void* p) {
  if (p == NULL) return 0;
  if (is_guarded(p)) return meta_of(p)->size;
  static size_t (*real)(void*);
  if (real == NULL) real = (size_t(*)(void*))dlsym(RTLD_NEXT, "malloc_usable_size");
  return real(p);
}

__attribute__((destructor)) static void report(void) {
  char msg[120];
  int n = snprintf(msg, sizeof(msg), "small_alloc_guard: %zu allocations guarded\n", (size_t)atomic_load(&next_slot));
  if (n > 0) write(2, msg, (size_t)n);
}
