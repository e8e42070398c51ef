/* small_alloc_guard.so: an LD_PRELOAD debugging aid for issue 18's heap corruption (docs/snapshot_stress.md).
 *
 * Electric-fence style, for a size range only: every malloc/calloc/realloc/posix_memalign/memalign/aligned_alloc
 * request whose size lies in ILG_GUARD_SIZES (ranges "LO-HI[,LO-HI...]", default "17-24": the 32-byte chunks the
 * damaged cores showed) gets a slot of two pages in one reserved arena: a data page whose END is the block's end
 * (rounded up to the block's alignment, 16 by default; ILG_GUARD_ALIGN=8 puts a 17..24-byte block at page_end-24),
 * then a PROT_NONE guard page. So a write from the block's start that goes 32 bytes (16-byte alignment; 24 bytes with
 * ILG_GUARD_ALIGN=8) or more past it faults at once, on the writer's stack: the core names the writer. The bytes
 * between the requested size and the rounded end are a canary, checked at free (a shorter overrun aborts there,
 * naming the block). A freed slot's data page becomes PROT_NONE and goes into a FIFO quarantine of ILG_GUARD_QUARANTINE
 * slots (default 50000) before it is reused, so a write or read after free faults too.
 *
 * Aligned requests keep their alignment (Mesa's align_malloc asks 64: an 18-byte block then ends 64 bytes before
 * the guard page, and only the canary sees a shorter overrun) unless ILG_GUARD_ALIGN_CAP=16 caps it (the block then
 * sits like a malloc'ed one). ILG_GUARD_LOG_ALIGNED=1 prints a backtrace of every guarded aligned allocation.
 *
 * ILG_GUARD_LIB (optional): only allocations whose immediate caller lies in a library whose path contains it (the
 * older mode; operator new's caller is libstdc++, so leave it unset to guard everything). The first bytes of each
 * data page hold struct Meta (size, caller, serial, ILG_GUARD_BT=1: a backtrace of the allocation), for gdb.
 *
 * Every live slot costs about two memory mappings (vm.max_map_count, 65530 by default: raise it, e.g.
 * `sysctl -w vm.max_map_count=1048576`): the shim reads the limit and guards at most (limit - 20000) / 2 live slots,
 * falling back to glibc above that (counted, printed at exit with the other counters). Everything else is glibc's
 * (__libc_malloc & co., no dlsym at start-up). free/realloc/malloc_usable_size tell the shim's pointers by the
 * arena's address range.
 *
 * Built by scripts/snapshot_stress.sh when ILG_GUARD=1 (cc -shared -fPIC -O2 -o ... small_alloc_guard.c -ldl
 * -lpthread). */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <execinfo.h>
#include <link.h>
#include <pthread.h>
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
#define SLOT_BYTES (2 * PAGE)
#define MAX_SLOTS (4UL << 20) /* 32 GiB of address space, reserved PROT_NONE, NORESERVE */
#define CANARY 0xa5
#define MAGIC 0x6775617264ULL
#define MAX_RANGES 8

struct Meta {
  uint64_t magic;
  uint64_t size;
  uint64_t rounded;
  void* caller;
  uint64_t serial;
  uint64_t freed; /* 0 live, 1 freed (the page is PROT_NONE then: only a core shows it) */
  void* bt[16];
};

static char* arena;
static size_t ranges[MAX_RANGES][2];
static int n_ranges;
static size_t min_align = 16;
static size_t quarantine = 50000;
static size_t max_live = 20000;
static int want_bt;
static size_t align_cap = PAGE / 4; /* ILG_GUARD_ALIGN_CAP */
static int log_aligned;             /* ILG_GUARD_LOG_ALIGNED */
static atomic_int init_state;       /* 0 none, 1 in progress, 2 done */
static __thread int in_guard;
static atomic_uintptr_t lib_lo, lib_hi;
static int lib_filter;

/* Slot bookkeeping under one mutex: a bump index for fresh slots and a FIFO ring of freed ones. */
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static size_t next_fresh, live;
static uint32_t* ring;
static size_t ring_cap, ring_head, ring_count;
static atomic_ulong n_guarded, n_fallback, n_freed, serial;

static void say(const char* msg) { (void)!write(2, msg, strlen(msg)); }

static void parse_sizes(const char* s) {
  n_ranges = 0;
  while (s != NULL && *s != '\0' && n_ranges < MAX_RANGES) {
    char* end;
    size_t lo = strtoul(s, &end, 10), hi = lo;
    if (*end == '-') hi = strtoul(end + 1, &end, 10);
    if (lo > 0 && hi >= lo && hi <= PAGE / 2) {
      ranges[n_ranges][0] = lo;
      ranges[n_ranges][1] = hi;
      ++n_ranges;
    }
    s = (*end == ',') ? end + 1 : NULL;
  }
}

static void init(void) {
  int expected = 0;
  if (!atomic_compare_exchange_strong(&init_state, &expected, 1)) {
    while (atomic_load(&init_state) != 2) {
    }
    return;
  }
  in_guard = 1;
  const char* s = getenv("ILG_GUARD_SIZES");
  parse_sizes(s != NULL ? s : "17-24");
  const char* a = getenv("ILG_GUARD_ALIGN");
  if (a != NULL && strtoul(a, NULL, 10) == 8) min_align = 8;
  const char* q = getenv("ILG_GUARD_QUARANTINE");
  if (q != NULL) quarantine = strtoul(q, NULL, 10);
  want_bt = getenv("ILG_GUARD_BT") != NULL;
  const char* cap = getenv("ILG_GUARD_ALIGN_CAP");
  if (cap != NULL && strtoul(cap, NULL, 10) >= 8) align_cap = strtoul(cap, NULL, 10);
  log_aligned = getenv("ILG_GUARD_LOG_ALIGNED") != NULL;
  lib_filter = getenv("ILG_GUARD_LIB") != NULL;
  long map_count = 65530;
  FILE* f = fopen("/proc/sys/vm/max_map_count", "r");
  if (f != NULL) {
    if (fscanf(f, "%ld", &map_count) != 1) map_count = 65530;
    fclose(f);
  }
  max_live = map_count > 40000 ? (size_t)(map_count - 20000) / 2 : 10000;
  if (max_live + quarantine + 16 > MAX_SLOTS) quarantine = MAX_SLOTS - max_live - 16;
  ring_cap = quarantine + max_live + 16;
  void* r = mmap(NULL, ring_cap * sizeof(uint32_t), PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  void* p = mmap(NULL, MAX_SLOTS * SLOT_BYTES, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (p != MAP_FAILED && r != MAP_FAILED) {
    ring = r;
    arena = p;
  }
  char msg[400];
  int off = snprintf(msg, sizeof(msg), "small_alloc_guard[%d]: sizes", (int)getpid());
  for (int i = 0; i < n_ranges && off < 300; ++i)
    off += snprintf(msg + off, sizeof(msg) - off, " %zu-%zu", ranges[i][0], ranges[i][1]);
  snprintf(msg + off, sizeof(msg) - off,
           ", align %zu, quarantine %zu, at most %zu live (max_map_count %ld)%s, arena %p\n", min_align, quarantine,
           max_live, map_count, lib_filter ? ", caller filter" : "", (void*)arena);
  say(msg);
  in_guard = 0;
  atomic_store(&init_state, 2);
}

static int find_lib(struct dl_phdr_info* info, size_t size, void* data) {
  (void)size;
  const char* want = data;
  if (info->dlpi_name == NULL || strstr(info->dlpi_name, want) == NULL) return 0;
  uintptr_t lo = UINTPTR_MAX, hi = 0;
  for (int i = 0; i < info->dlpi_phnum; ++i) {
    const ElfW(Phdr)* ph = &info->dlpi_phdr[i];
    if (ph->p_type != PT_LOAD || !(ph->p_flags & PF_X)) continue;
    uintptr_t b = info->dlpi_addr + ph->p_vaddr;
    if (b < lo) lo = b;
    if (b + ph->p_memsz > hi) hi = b + ph->p_memsz;
  }
  if (hi > lo) {
    atomic_store(&lib_lo, lo);
    atomic_store(&lib_hi, hi);
  }
  return 1;
}

/* With ILG_GUARD_LIB the library may be dlopened later (swrast_dri by libGLX_mesa): look it up after each dlopen. */
void* dlopen(const char* file, int flags) {
  static void* (*real)(const char*, int);
  if (real == NULL) real = (void* (*)(const char*, int))dlsym(RTLD_NEXT, "dlopen");
  void* h = real(file, flags);
  const char* want = getenv("ILG_GUARD_LIB");
  if (h != NULL && want != NULL && atomic_load(&lib_hi) == 0) dl_iterate_phdr(find_lib, (void*)want);
  return h;
}

static int is_guarded(const void* p) {
  return arena != NULL && (const char*)p >= arena && (const char*)p < arena + MAX_SLOTS * SLOT_BYTES;
}

static int wants(size_t size, void* caller) {
  if (in_guard || size == 0 || size > PAGE / 2) return 0;
  if (atomic_load(&init_state) != 2) init();
  if (arena == NULL) return 0;
  int hit = 0;
  for (int i = 0; i < n_ranges; ++i) hit |= size >= ranges[i][0] && size <= ranges[i][1];
  if (!hit) return 0;
  if (lib_filter) {
    uintptr_t c = (uintptr_t)caller;
    return c >= atomic_load(&lib_lo) && c < atomic_load(&lib_hi);
  }
  return 1;
}

/* A slot index, or -1 when the live limit is reached. Freed slots are reused only once the quarantine is full. */
static long take_slot(void) {
  long slot = -1;
  pthread_mutex_lock(&lock);
  if (live < max_live) {
    if (ring_count > quarantine) {
      slot = ring[ring_head];
      ring_head = (ring_head + 1) % ring_cap;
      --ring_count;
    } else if (next_fresh < MAX_SLOTS) {
      slot = (long)next_fresh++;
    }
    if (slot >= 0) ++live;
  }
  pthread_mutex_unlock(&lock);
  return slot;
}

static void give_slot(size_t slot) {
  pthread_mutex_lock(&lock);
  ring[(ring_head + ring_count) % ring_cap] = (uint32_t)slot;
  ++ring_count;
  --live;
  pthread_mutex_unlock(&lock);
}

static void* guarded_alloc(size_t size, size_t align, void* caller) {
  if (align < min_align) align = min_align; /* malloc passes min_align: 16, or 8 with ILG_GUARD_ALIGN=8 */
  if (align > PAGE / 4) return NULL;
  long slot = take_slot();
  if (slot < 0) {
    atomic_fetch_add(&n_fallback, 1);
    return NULL;
  }
  char* page = arena + (size_t)slot * SLOT_BYTES; /* data page; the guard page after it stays PROT_NONE */
  if (mprotect(page, PAGE, PROT_READ | PROT_WRITE) != 0) {
    give_slot((size_t)slot);
    atomic_fetch_add(&n_fallback, 1);
    return NULL;
  }
  size_t rounded = (size + align - 1) & ~(align - 1);
  char* user = page + PAGE - rounded;
  memset(user + size, CANARY, rounded - size);
  struct Meta* meta = (struct Meta*)page;
  meta->magic = MAGIC;
  meta->size = size;
  meta->rounded = rounded;
  meta->caller = caller;
  meta->serial = atomic_fetch_add(&serial, 1);
  meta->freed = 0;
  if (want_bt) {
    in_guard = 1;
    backtrace(meta->bt, 16);
    in_guard = 0;
  }
  atomic_fetch_add(&n_guarded, 1);
  return user;
}

static struct Meta* meta_of(const void* p) { return (struct Meta*)((uintptr_t)p & ~(PAGE - 1)); }

static void guarded_free(void* p) {
  struct Meta* meta = meta_of(p); /* faults here if p was already freed: a double free, named by the core */
  char* page = (char*)meta;
  if (meta->magic != MAGIC || (char*)p != page + PAGE - meta->rounded) {
    char msg[160];
    snprintf(msg, sizeof(msg), "small_alloc_guard: free(%p): not the start of a guarded block\n", p);
    say(msg);
    abort();
  }
  const unsigned char* c = (const unsigned char*)p + meta->size;
  for (size_t k = meta->size; k < meta->rounded; ++k, ++c) {
    if (*c != CANARY) {
      char msg[200];
      snprintf(msg, sizeof(msg),
               "small_alloc_guard: %zu-byte block %p (allocated from %p) written past its end at byte %zu\n",
               (size_t)meta->size, p, meta->caller, k);
      say(msg);
      abort();
    }
  }
  meta->freed = 1;
  mprotect(page, PAGE, PROT_NONE); /* no madvise: a syscall less; quarantined pages stay resident (4 KiB each) */
  atomic_fetch_add(&n_freed, 1);
  give_slot((size_t)(page - arena) / SLOT_BYTES);
}

void* malloc(size_t size) {
  void* caller = __builtin_return_address(0);
  if (wants(size, caller)) {
    void* p = guarded_alloc(size, min_align, caller);
    if (p != NULL) return p;
  }
  return __libc_malloc(size);
}

void* calloc(size_t n, size_t size) {
  void* caller = __builtin_return_address(0);
  if (size != 0 && n <= (PAGE / 2) / size && wants(n * size, caller)) {
    void* p = guarded_alloc(n * size, min_align, caller);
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
  if (p == NULL) return malloc(size);
  if (!is_guarded(p)) {
    if (!wants(size, caller)) return __libc_realloc(p, size);
    /* glibc block into a guarded one: copy what glibc says is there, at most the new size */
    static size_t (*usable)(void*);
    if (usable == NULL) usable = (size_t(*)(void*))dlsym(RTLD_NEXT, "malloc_usable_size");
    void* q = guarded_alloc(size, min_align, caller);
    if (q == NULL) return __libc_realloc(p, size);
    size_t old = usable(p);
    memcpy(q, p, old < size ? old : size);
    __libc_free(p);
    return q;
  }
  if (size == 0) {
    guarded_free(p);
    return NULL;
  }
  size_t old = meta_of(p)->size;
  void* q = wants(size, caller) ? guarded_alloc(size, min_align, caller) : NULL;
  if (q == NULL) q = __libc_malloc(size);
  if (q == NULL) return NULL;
  memcpy(q, p, old < size ? old : size);
  guarded_free(p);
  return q;
}

static void* aligned_from(size_t align, size_t size, void* caller) {
  if (wants(size, caller)) {
    if (log_aligned) {
      char msg[120];
      snprintf(msg, sizeof(msg), "small_alloc_guard: aligned(%zu, %zu) from:\n", align, size);
      say(msg);
      void* bt[16];
      in_guard = 1;
      int n = backtrace(bt, 16);
      backtrace_symbols_fd(bt, n, 2);
      in_guard = 0;
    }
    /* Mesa's align_malloc asks 64 for texture and buffer data: a cap of 16 puts a small block's end 32 bytes or
     * less before the guard page (the requested alignment is then not kept: a debugging trade, off by default). */
    void* p = guarded_alloc(size, align < align_cap ? align : align_cap, caller);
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
  char msg[240];
  snprintf(msg, sizeof(msg),
           "small_alloc_guard[%d]: %lu allocations guarded, %lu freed, %lu fell back to glibc (live limit), %zu slots "
           "used\n",
           (int)getpid(), (unsigned long)atomic_load(&n_guarded), (unsigned long)atomic_load(&n_freed),
           (unsigned long)atomic_load(&n_fallback), next_fresh);
  say(msg);
}
