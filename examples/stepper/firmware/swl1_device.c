/* swl1_device.c — see swl1_device.h. Mirrors DeviceModel (protocol.hpp) line by line for
 * the receiver; the differential test (test_firmware_core.cpp) holds the two together. */
#include "swl1_device.h"

enum { MODE_HOLD = 0, MODE_VELOCITY = 1, MODE_SEGMENT = 2, MODE_RAMP = 3 };

/* Crossings advanced per tick at most (a catch-up after E takes over is one or two). */
#define MAX_CROSSINGS_PER_TICK 8
#define NANOSTEPS_PER_STEP ((uint32_t)1000000000UL)

swl1_limits swl1_default_limits(void) {
  swl1_limits l;
  l.max_millisteps_per_s = 3000000UL;
  l.max_segment_us = 3600000000UL;
  l.max_segments = SWL1_SEGMENT_CAPACITY;
  l.watchdog_us = 200000UL;
  l.decel_millisteps_per_s_per_us = 10;
  l.min_step_interval_us = 1000000000UL / l.max_millisteps_per_s - 25;
  return l;
}

uint16_t swl1_checksum(const char* bytes, size_t length) {
  uint16_t crc = 0xFFFF;
  size_t i;
  int bit;
  for (i = 0; i < length; ++i) {
    crc = (uint16_t)(crc ^ ((uint16_t)(uint8_t)bytes[i] << 8));
    for (bit = 0; bit < 8; ++bit)
      crc = (uint16_t)((crc & 0x8000) ? (uint16_t)(crc << 1) ^ 0x1021 : (uint16_t)(crc << 1));
  }
  return crc;
}

int swl1_init(swl1_device* d, const swl1_limits* limits) {
  size_t i;
  unsigned char* raw = (unsigned char*)d;
  if (limits->max_segments < 1 || limits->max_segments > SWL1_SEGMENT_CAPACITY) return -1;
  if (limits->max_millisteps_per_s < 1 || limits->max_segment_us < 1) return -1;
  /* positions and segment step counts must fit int32 */
  if ((uint64_t)limits->max_millisteps_per_s * limits->max_segment_us >= (uint64_t)2147483647UL * 1000000000ULL)
    return -1;
  for (i = 0; i < sizeof *d; ++i) raw[i] = 0;
  d->limits = *limits;
  d->direction = 1;
  d->last_step_t = 0u - limits->min_step_interval_us;
  return 0;
}

/* ---- shared-state helpers ------------------------------------------------------------- */

static int32_t read_target(const swl1_device* d) {
  int32_t v;
  SWL1_CRITICAL_BEGIN();
  v = d->target;
  SWL1_CRITICAL_END();
  return v;
}

int32_t swl1_position(const swl1_device* d) {
  int32_t v;
  SWL1_CRITICAL_BEGIN();
  v = d->position;
  SWL1_CRITICAL_END();
  return v;
}

uint8_t swl1_state(const swl1_device* d) { return d->state; }

/* Device clock at now_us: 0 while idle, held at max_segment_us once reached. */
static uint32_t device_clock(const swl1_device* d, uint32_t now_us) {
  uint32_t t;
  if (d->state == SWL1_STATE_IDLE) return 0;
  if (d->clock_held) return d->limits.max_segment_us;
  t = now_us - d->clock_start;
  return t >= d->limits.max_segment_us ? d->limits.max_segment_us : t;
}

/* round(x / 1000), halves away from zero (llround). */
static int32_t round_milli(int64_t x) { return (int32_t)(x >= 0 ? (x + 500) / 1000 : -((-x + 500) / 1000)); }

static uint32_t magnitude32(int32_t v) { return v < 0 ? (uint32_t)(-(int64_t)v) : (uint32_t)v; }

/* The ring (main loop; a division, so not in the tick, which steps its slot instead). Only
 * segments first … segment_count − 1 are held; slot_of is for those. */
static uint8_t slot_of(const swl1_device* d, uint16_t k) {
  return (uint8_t)(((uint16_t)d->first_slot + (uint16_t)(k - d->first)) % d->limits.max_segments);
}
static uint8_t next_slot(const swl1_device* d, uint8_t slot) {
  return (uint8_t)(slot + 1u >= d->limits.max_segments ? 0u : slot + 1u);
}
/* Where held segment k starts: the previous one's end (or the base for the oldest). */
static uint32_t start_of(const swl1_device* d, uint16_t k) {
  return k == d->first ? d->base_end_us : d->segments[slot_of(d, (uint16_t)(k - 1))].end_us;
}

/* ---- the reference (main loop) ---------------------------------------------------------- */

static int64_t schedule_reference_milli(const swl1_device* d, uint32_t t) {
  uint32_t start = d->base_end_us;
  int64_t p = d->base_position;
  uint16_t k;
  uint8_t slot = d->first_slot;
  for (k = d->first; k < d->segment_count; ++k, slot = next_slot(d, slot)) {
    const swl1_segment* s = &d->segments[slot];
    if (t < s->end_us) {
      const int64_t duration = (int64_t)(s->end_us - start);
      const int64_t moved = (int64_t)s->steps * (int64_t)(t > start ? t - start : 0); /* ≤ 2^31 · 2^32 */
      const int64_t whole = moved / duration, rem = moved % duration;
      return p * 1000 + whole * 1000 + rem * 1000 / duration;
    }
    p += s->steps;
    start = s->end_us;
  }
  return p * 1000;
}

/* DeviceModel::reference in millisteps at device time t. */
static int64_t reference_milli(const swl1_device* d, uint32_t t) {
  switch (d->state) {
    case SWL1_STATE_VELOCITY:
      return d->velocity_p0_milli +
             (int64_t)d->velocity_rate * (int64_t)(t > d->velocity_t0 ? t - d->velocity_t0 : 0) / 1000000;
    case SWL1_STATE_SCHEDULE: return schedule_reference_milli(d, t);
    case SWL1_STATE_STOPPED: return d->held_milli;
    case SWL1_STATE_WATCHDOG:
    case SWL1_STATE_UNDERRUN: return (int64_t)read_target(d) * 1000;
    default: return 0;
  }
}

/* ---- the step generator (tick; also called by the main loop inside a critical section) --- */

/* Start segment k (in `slot`, beginning at `start`), or the next one with steps, from its
 * beginning: the crossings of steps n over duration D at start + (2j − 1)·D / (2n),
 * j = 1 … n. Returns 1 (and changes nothing but the index) if that segment is not cleared
 * although the schedule goes on: an underrun, for the caller to ramp down from. */
static uint8_t load_segment(swl1_device* d, uint16_t k, uint8_t slot, uint32_t start) {
  const swl1_segment* s;
  uint32_t n;
  for (;;) {
    if (k >= d->cleared) {
      d->segment_index = k;
      d->segment_slot = slot;
      if (k < d->schedule_count) return 1;
      d->mode = MODE_HOLD; /* the schedule's end */
      return 0;
    }
    if (d->segments[slot].steps != 0) break;
    start = d->segments[slot].end_us;
    ++k;
    slot = next_slot(d, slot);
  }
  s = &d->segments[slot];
  n = magnitude32(s->steps);
  d->denominator = 2 * n;
  d->next_us = start + s->interval_us / 2; /* D / 2n = q/2 + r/2n, D = q·n + r */
  d->next_frac = s->interval_rem + (s->interval_us & 1u) * n;
  d->increment_us = s->interval_us;
  d->increment_frac = 2 * s->interval_rem;
  d->direction = s->steps < 0 ? -1 : 1;
  d->segment_index = k;
  d->segment_slot = slot;
  d->segment_done = 0;
  d->mode = MODE_SEGMENT;
  return 0;
}

static void advance_crossing(swl1_device* d) {
  d->next_us += d->increment_us;
  d->next_frac += d->increment_frac;
  if (d->next_frac >= d->denominator) {
    d->next_frac -= d->denominator;
    ++d->next_us;
  }
}

/* The rate (millisteps/s) of the running piece, for the watchdog's ramp. */
static uint32_t running_rate(const swl1_device* d) {
  if (d->mode == MODE_VELOCITY) return magnitude32(d->velocity_rate);
  if (d->mode == MODE_SEGMENT) return d->segments[d->segment_slot].rate_milli;
  return 0;
}

/* The reference's velocity at now_us (millisteps/s, signed) and the device clock since
 * which it holds (*since): what a motor that follows the reference smoothly (not step by
 * step) moves at; 0 while it holds. Between ticks the running segment may have ended
 * before the tick loaded the next: the segment is found from the clock, so the change is
 * at the knot end_us exactly (also when the tick, which decides steps ahead, has loaded it
 * early). For host-side plant models (crane_driver's closed loop);
 * the firmware does not use it. */
int32_t swl1_reference_rate(const swl1_device* d, uint32_t now_us, uint32_t* since) {
  const uint32_t t = device_clock(d, now_us);
  uint16_t i;
  *since = 0;
  if (d->state == SWL1_STATE_IDLE || d->clock_held) return 0;
  switch (d->mode) {
    case MODE_VELOCITY: *since = d->velocity_t0; return d->velocity_rate;
    case MODE_SEGMENT: {
      const swl1_segment* s;
      i = d->segment_index; /* the tick runs ahead of now_us (it decides steps early) */
      if (i > d->segment_count) i = d->segment_count;
      while (i > d->first && start_of(d, i) >= t) --i;
      while (i < d->segment_count && d->segments[slot_of(d, i)].end_us < t) ++i;
      *since = start_of(d, i);
      if (i >= d->segment_count) return 0;
      s = &d->segments[slot_of(d, i)];
      return s->steps < 0 ? -(int32_t)s->rate_milli : (int32_t)s->rate_milli;
    }
    case MODE_RAMP: *since = d->last_tick_t; return d->direction < 0 ? -(int32_t)d->ramp_rate : (int32_t)d->ramp_rate;
    default:
      /* a finished schedule: the tick holds from the last crossing, half a step before
       * the last knot, which the reference reaches at its rate */
      if (d->state == SWL1_STATE_SCHEDULE && d->segment_count > d->first) {
        const uint16_t k = (uint16_t)(d->segment_count - 1);
        const swl1_segment* last = &d->segments[slot_of(d, k)];
        if (t < last->end_us && last->steps != 0) {
          *since = start_of(d, k);
          return last->steps < 0 ? -(int32_t)last->rate_milli : (int32_t)last->rate_milli;
        }
        *since = last->end_us;
      }
      return 0;
  }
}

/* Decelerate from `rate` (millisteps/s) in the running direction to rest, a step being
 * `phase` nanosteps along; Q then reports `state`. */
static void start_ramp(swl1_device* d, uint32_t t, uint32_t rate, uint32_t phase, uint8_t state) {
  d->ramp_rate = rate;
  d->ramp_phase = phase;
  d->mode = MODE_RAMP;
  d->state = state;
  d->last_tick_t = t; /* the ramp integrates from now */
  if (state == SWL1_STATE_WATCHDOG)
    ++d->watchdog_stops;
  else
    ++d->underrun_stops;
}

/* The watchdog's stop: the ramp continues the phase the piece had reached (a step is due
 * in (next − t) µs at `rate` nanosteps/µs). */
static void start_watchdog_ramp(swl1_device* d, uint32_t t) {
  const uint32_t rate = running_rate(d);
  const uint32_t remaining = d->next_us > t ? d->next_us - t : 0;
  const uint64_t left = (uint64_t)remaining * rate;
  start_ramp(d, t, rate, left >= NANOSTEPS_PER_STEP ? 0 : (uint32_t)(NANOSTEPS_PER_STEP - left), SWL1_STATE_WATCHDOG);
}

/* The next now_us at which the tick has something to do (see swl1_tick_due), at most 2^30 µs
 * ahead; t is the device clock at now_us. Distances, not instants: the clock's end may be
 * further ahead than a signed 32-bit difference reaches. */
static void schedule_wake(swl1_device* d, uint32_t now_us, uint32_t t) {
  uint32_t wait = 0x40000000UL;
  if (d->position != d->target) { /* a step is pending: when the pulse spacing allows it */
    const uint32_t since = t - d->last_step_t;
    wait = since >= d->limits.min_step_interval_us ? 0 : d->limits.min_step_interval_us - since;
  } else if (d->mode == MODE_RAMP) { /* when the phase completes at the present rate (early: it falls) */
    wait = d->ramp_rate ? (NANOSTEPS_PER_STEP - d->ramp_phase) / d->ramp_rate : 0;
    if (wait > 1000) wait = 1000;
  } else if (d->mode == MODE_VELOCITY || d->mode == MODE_SEGMENT) {
    const uint32_t crossing = d->next_us + (d->next_frac != 0);
    const uint32_t to_crossing = crossing > t ? crossing - t : 0;
    const uint32_t to_end = d->limits.max_segment_us - t;
    if (to_crossing < wait) wait = to_crossing;
    if (to_end < wait) wait = to_end;
    if (d->limits.watchdog_us != 0) {
      const int32_t to_bark = (int32_t)(d->last_frame_us + d->limits.watchdog_us + 1 - now_us);
      if (to_bark <= 0)
        wait = 0;
      else if ((uint32_t)to_bark < wait)
        wait = (uint32_t)to_bark;
    }
  }
  d->wake_us = now_us + wait;
}

static uint8_t pins(const swl1_device* d, uint8_t step) {
  return (uint8_t)(step | (d->dir_negative ? SWL1_DIR_NEGATIVE : 0));
}

/* The motor follows the target, one step per tick, never against the running piece,
 * never faster than min_step_interval_us; a direction change costs a tick. */
static uint8_t follow(swl1_device* d, uint32_t t) {
  int8_t want;
  if (d->position == d->target) return pins(d, 0);
  want = d->target > d->position ? 1 : -1;
  if (d->mode != MODE_HOLD && want != d->direction) return pins(d, 0);
  if (t - d->last_step_t < d->limits.min_step_interval_us) return pins(d, 0);
  if ((want < 0) != (d->dir_negative != 0)) {
    d->dir_negative = want < 0;
    return pins(d, 0);
  }
  d->position += want;
  d->last_step_t = t;
  return pins(d, SWL1_STEP);
}

uint8_t swl1_tick(swl1_device* d, uint32_t now_us) {
  uint32_t t;
  int crossings = 0;
  uint8_t out;
  d->wake_now = 0;
  if (d->state == SWL1_STATE_IDLE) {
    d->wake_us = now_us + 0x40000000UL;
    return pins(d, 0);
  }
  t = device_clock(d, now_us);
  if (t >= d->limits.max_segment_us && !d->clock_held) d->clock_held = 1;
  if (d->clock_held && d->mode != MODE_RAMP) d->mode = MODE_HOLD; /* past the clock's range the reference holds */

  if ((d->mode == MODE_VELOCITY || d->mode == MODE_SEGMENT) && d->limits.watchdog_us != 0 &&
      (int32_t)(now_us - d->last_frame_us) > (int32_t)d->limits.watchdog_us)
    start_watchdog_ramp(d, t);

  switch (d->mode) {
    case MODE_VELOCITY:
      while (crossings++ < MAX_CROSSINGS_PER_TICK && (t > d->next_us || (t == d->next_us && d->next_frac == 0))) {
        d->target += d->direction;
        advance_crossing(d);
      }
      break;
    case MODE_SEGMENT:
      while (d->mode == MODE_SEGMENT && crossings++ < MAX_CROSSINGS_PER_TICK &&
             (t > d->next_us || (t == d->next_us && d->next_frac == 0))) {
        d->target += d->direction;
        if (++d->segment_done >= (int32_t)magnitude32(d->segments[d->segment_slot].steps)) {
          const swl1_segment* done = &d->segments[d->segment_slot];
          /* an underrun: the reference has just crossed to the segment's last whole step, so
           * the ramp's first step is a whole step further (phase 0) */
          if (load_segment(d, (uint16_t)(d->segment_index + 1), next_slot(d, d->segment_slot), done->end_us))
            start_ramp(d, t, done->rate_milli, 0, SWL1_STATE_UNDERRUN);
        } else {
          advance_crossing(d);
        }
      }
      break;
    case MODE_RAMP: {
      const uint32_t dt = t - d->last_tick_t;
      const uint32_t step = dt > 1000 ? 1000 : dt; /* rate·dt < 2^32 */
      const uint32_t drop = d->limits.decel_millisteps_per_s_per_us * step;
      d->last_tick_t = t;
      if (d->ramp_rate <= drop) {
        d->ramp_rate = 0;
        d->mode = MODE_HOLD; /* at rest; state stays WATCHDOG */
      } else {
        d->ramp_rate -= drop;
        d->ramp_phase += d->ramp_rate * step;
        while (d->ramp_phase >= NANOSTEPS_PER_STEP) {
          d->ramp_phase -= NANOSTEPS_PER_STEP;
          d->target += d->direction;
        }
      }
      break;
    }
    default: break;
  }
  out = follow(d, t);
  schedule_wake(d, now_us, t);
  if (crossings > MAX_CROSSINGS_PER_TICK) d->wake_us = now_us; /* more to catch up */
  return out;
}

/* ---- the receiver ----------------------------------------------------------------------- */

typedef struct message {
  char command;
  uint32_t seq;
  uint8_t arg_count; /* all of them; the first three are kept */
  int64_t args[3];
} message;

static int is_body_char(char c) { return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == ' '; }

static int upper_hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/* Canonical decimal int64 ("0" or [-]<1-9><0-9>*), as detail::parse_int64. */
static int parse_int64(const char* s, uint8_t n, int64_t* out) {
  const int negative = n > 0 && s[0] == '-';
  uint64_t v = 0;
  uint8_t i;
  const uint64_t max = (uint64_t)INT64_MAX;
  if (negative) {
    ++s;
    --n;
  }
  if (n == 0 || n > 19) return 0;
  if (s[0] == '0' && (n > 1 || negative)) return 0;
  for (i = 0; i < n; ++i) {
    if (s[i] < '0' || s[i] > '9') return 0;
    v = v * 10 + (uint64_t)(s[i] - '0');
  }
  if (v > max + (negative ? 1u : 0u)) return 0;
  *out = negative ? (v == max + 1 ? INT64_MIN : -(int64_t)v) : (int64_t)v;
  return 1;
}

enum { PARSE_OK = 0, PARSE_SYNTAX, PARSE_CHECKSUM };

/* parse_line on a line without its terminator. *readable: the CRC field matched. */
static int parse(const char* line, uint8_t length, message* m, int* readable) {
  uint8_t body, i, start, token = 0;
  unsigned crc = 0;
  *readable = 0;
  if (length > SWL1_MAX_LINE) return PARSE_SYNTAX;
  if (length < 5 || line[length - 5] != '*') return PARSE_SYNTAX;
  body = (uint8_t)(length - 5);
  for (i = body + 1; i < length; ++i) {
    const int h = upper_hex(line[i]);
    if (h < 0) return PARSE_SYNTAX;
    crc = crc * 16 + (unsigned)h;
  }
  if (swl1_checksum(line, body) != crc) return PARSE_CHECKSUM;
  *readable = 1;
  for (i = 0; i < body; ++i)
    if (!is_body_char(line[i])) return PARSE_SYNTAX;
  if (body == 0 || line[0] == ' ' || line[body - 1] == ' ') return PARSE_SYNTAX;
  for (i = 1; i < body; ++i)
    if (line[i] == ' ' && line[i - 1] == ' ') return PARSE_SYNTAX;
  m->arg_count = 0;
  for (start = 0, i = 0; i <= body; ++i) {
    const char* tok;
    uint8_t n;
    if (i < body && line[i] != ' ') continue;
    tok = line + start;
    n = (uint8_t)(i - start);
    if (token == 0) {
      if (n != 1 || !(tok[0] >= 'A' && tok[0] <= 'Z')) return PARSE_SYNTAX;
      m->command = tok[0];
    } else if (token == 1) {
      int64_t seq;
      if (tok[0] == '-' || !parse_int64(tok, n, &seq) || seq > 0xFFFFFFFFLL) return PARSE_SYNTAX;
      m->seq = (uint32_t)seq;
    } else if (m->command == 'N') {
      uint8_t j;
      if (token > 2) return PARSE_SYNTAX;
      for (j = 0; j < n; ++j)
        if (!(tok[j] >= 'A' && tok[j] <= 'Z')) return PARSE_SYNTAX;
    } else {
      int64_t v;
      if (!parse_int64(tok, n, &v)) return PARSE_SYNTAX;
      if (m->arg_count < 3) m->args[m->arg_count] = v;
      ++m->arg_count;
    }
    ++token;
    start = (uint8_t)(i + 1);
  }
  if (token < 2) return PARSE_SYNTAX;
  if (m->command == 'N' && token != 3) return PARSE_SYNTAX;
  return PARSE_OK;
}

/* ---- replies ------------------------------------------------------------------------------ */

static size_t append_text(char* out, size_t at, const char* s) {
  while (*s) out[at++] = *s++;
  return at;
}

static size_t append_u32(char* out, size_t at, uint32_t v) {
  char digits[10];
  int n = 0;
  do {
    digits[n++] = (char)('0' + v % 10);
    v /= 10;
  } while (v);
  while (n) out[at++] = digits[--n];
  return at;
}

static size_t append_i32(char* out, size_t at, int32_t v) {
  if (v < 0) {
    out[at++] = '-';
    return append_u32(out, at, magnitude32(v));
  }
  return append_u32(out, at, (uint32_t)v);
}

/* body in out[0 … at) → "body*CCCC\n\0"; returns the length. */
static size_t finish_reply(char* out, size_t at) {
  static const char hex[] = "0123456789ABCDEF";
  const uint16_t c = swl1_checksum(out, at);
  int shift;
  out[at++] = '*';
  for (shift = 12; shift >= 0; shift -= 4) out[at++] = hex[(c >> shift) & 15];
  out[at++] = '\n';
  out[at] = 0;
  return at;
}

static size_t reply_ack(char* out, uint32_t seq) {
  size_t at = append_text(out, 0, "A ");
  return finish_reply(out, append_u32(out, at, seq));
}

static size_t reply_nack(char* out, uint32_t seq, const char* reason) {
  size_t at = append_text(out, 0, "N ");
  at = append_u32(out, at, seq);
  out[at++] = ' ';
  return finish_reply(out, append_text(out, at, reason));
}

/* ---- executing lines ---------------------------------------------------------------------- */

/* What the tick executes next, worked out by the main loop outside the critical section
 * (its divisions take hundreds of µs on an AVR) and then committed inside it. */
typedef struct piece {
  uint8_t mode;
  int8_t direction;
  uint16_t segment_index; /* mode segment */
  uint8_t segment_slot;
  uint32_t segment_start; /* load_from: where segment_index starts */
  uint8_t load_from;      /* 1: start segment `segment_index` (or a later one) from its beginning */
  int32_t target;
  int32_t segment_done;
  uint32_t next_us, next_frac, denominator, increment_us, increment_frac;
} piece;

static void commit(swl1_device* d, const piece* p) {
  d->target = p->target;
  if (p->load_from) {
    /* E checked that no underrun has been reached (underrun_reached): the segment loaded is cleared */
    if (load_segment(d, p->segment_index, p->segment_slot, p->segment_start)) d->mode = MODE_HOLD;
  } else {
    d->mode = p->mode;
    d->direction = p->direction;
    d->segment_index = p->segment_index;
    d->segment_slot = p->segment_slot;
    d->segment_done = p->segment_done;
    d->next_us = p->next_us;
    d->next_frac = p->next_frac;
    d->denominator = p->denominator;
    d->increment_us = p->increment_us;
    d->increment_frac = p->increment_frac;
  }
  d->wake_now = 1;
}

/* A V at d->velocity_rate from p0 at device time t: crossings of the half-integers from p0
 * on at |rate| nanosteps/µs. */
static void plan_velocity(const swl1_device* d, int64_t p0_milli, uint32_t t, piece* p) {
  const uint32_t rate = magnitude32(d->velocity_rate);
  p->load_from = 0;
  p->target = round_milli(p0_milli);
  p->mode = MODE_HOLD;
  p->direction = d->velocity_rate < 0 ? -1 : 1;
  p->segment_index = 0;
  p->segment_slot = 0;
  p->segment_start = 0;
  p->segment_done = 0;
  p->next_us = p->next_frac = p->denominator = p->increment_us = p->increment_frac = 0;
  if (rate == 0 || d->clock_held) return;
  {
    const int64_t boundary = (int64_t)p->target * 1000 + 500 * p->direction;
    int64_t gap = (boundary - p0_milli) * p->direction; /* millisteps to the next crossing, 0 … 1000 */
    uint32_t num;
    if (gap < 0) gap = 0;
    if (gap > 1000) gap = 1000;
    num = (uint32_t)gap * 1000000UL; /* µs · rate */
    p->denominator = rate;
    p->next_us = t + num / rate;
    p->next_frac = num % rate;
    p->increment_us = 1000000000UL / rate;
    p->increment_frac = 1000000000UL % rate;
    p->mode = MODE_VELOCITY;
  }
}

/* E accepted at device time t: the schedule takes over from where it is at t (no segment
 * has been freed yet: slot k holds segment k). */
static void plan_take_over(const swl1_device* d, uint32_t t, piece* p) {
  uint32_t start = 0;
  int32_t before = 0;
  uint16_t m;
  for (m = 0; m < d->segment_count && t >= d->segments[m].end_us; ++m) {
    before += d->segments[m].steps;
    start = d->segments[m].end_us;
  }
  p->target = before;
  p->load_from = 1;
  /* past the end (or an empty segment m): load_segment goes on from the next one */
  p->segment_index = (uint16_t)(m + 1);
  p->segment_slot = (uint8_t)(m + 1 >= d->limits.max_segments ? 0 : m + 1);
  p->segment_start = m < d->segment_count ? d->segments[m].end_us : start;
  if (m >= d->segment_count) {
    p->segment_index = m;
    p->segment_slot = (uint8_t)(m >= d->limits.max_segments ? 0 : m);
    p->segment_start = start;
    return;
  }
  {
    const swl1_segment* s = &d->segments[m];
    const uint32_t n = magnitude32(s->steps);
    const uint64_t duration = s->end_us - start;
    uint64_t j, num;
    if (n == 0) return;
    /* crossings j with (2j − 1)·D ≤ 2n·τ */
    j = (2 * (uint64_t)n * (t - start) + duration) / (2 * duration);
    if (j > n) j = n;
    p->target = before + (s->steps < 0 ? -(int32_t)j : (int32_t)j);
    if (j == n) return;
    num = (2 * j + 1) * duration; /* crossing j + 1 at start + (2j + 1)·D / 2n */
    p->load_from = 0;
    p->mode = MODE_SEGMENT;
    p->direction = s->steps < 0 ? -1 : 1;
    p->segment_index = m;
    p->segment_slot = (uint8_t)m;
    p->segment_done = (int32_t)j;
    p->denominator = 2 * n;
    p->next_us = start + (uint32_t)(num / (2 * n));
    p->next_frac = (uint32_t)(num % (2 * n));
    p->increment_us = s->interval_us;
    p->increment_frac = 2 * s->interval_rem;
  }
}

/* ---- streamed schedules (main loop) ------------------------------------------------------ */

/* Steps the ramp needs to come to rest from rate_milli: at most rate² / (2·decel) (the
 * ramp's sum falls short of the integral: it lowers the rate before each advance), + 1. */
static uint32_t stop_steps(const swl1_device* d, uint32_t rate_milli) {
  const uint64_t decel = d->limits.decel_millisteps_per_s_per_us;
  if (rate_milli == 0) return 0;
  if (decel == 0) return UINT32_MAX; /* no ramp: never enter a segment the host may not follow */
  return (uint32_t)((uint64_t)rate_milli * rate_milli / (2 * decel * 1000000000ULL)) + 1;
}

/* Advance `cleared` over the segments received (see the file comment): a segment with
 * steps needs, among the received segments after it, a knot at least stop_steps beyond
 * its end in its direction; once all are received, all are. */
static void update_cleared(swl1_device* d) {
  uint16_t k = d->cleared;
  if (d->segment_count >= d->schedule_count) {
    k = d->segment_count;
  } else {
    while (k < d->segment_count) {
      const swl1_segment* s = &d->segments[slot_of(d, k)];
      if (s->steps != 0) {
        /* positions fit 32 bits (swl1_init), so do the sums over held segments */
        const uint32_t need = stop_steps(d, s->rate_milli);
        int32_t beyond = 0;
        uint16_t j;
        uint8_t slot = slot_of(d, k);
        int ok = 0;
        for (j = (uint16_t)(k + 1); j < d->segment_count && !ok; ++j) {
          int32_t ahead;
          slot = next_slot(d, slot);
          beyond += d->segments[slot].steps;
          ahead = s->steps < 0 ? -beyond : beyond;
          ok = ahead >= 0 && (uint32_t)ahead >= need;
        }
        if (!ok) break;
      }
      ++k;
    }
  }
  /* no wake_now: the tick reads `cleared` only at a knot, when it runs anyway (a forced
   * full tick for every segment line would delay the pulses it decides) */
  SWL1_CRITICAL_BEGIN();
  d->cleared = k;
  SWL1_CRITICAL_END();
}

/* Whether the running schedule has reached segment `cleared` (not cleared, the schedule
 * not complete) by device time t: the tick enters it at the last crossing of the last
 * segment with steps before it (zero-step segments are passed at once), or at E if there
 * is none. The same rule as DeviceModel's, from the clock alone. */
static int underrun_reached(const swl1_device* d, uint32_t t) {
  uint16_t j = d->cleared;
  if (d->cleared >= d->schedule_count) return 0;
  while (j > d->first) {
    const swl1_segment* s = &d->segments[slot_of(d, (uint16_t)(j - 1))];
    if (s->steps != 0) {
      const uint32_t start = start_of(d, (uint16_t)(j - 1));
      const uint64_t n = magnitude32(s->steps), duration = s->end_us - start;
      if (t >= s->end_us) return 1;
      if (t < start) return 0;
      /* the last crossing, at start + (2n − 1)·D / 2n; 2n·(t − start) < 2n·D < 2^64 */
      return 2 * n * (t - start) >= (2 * n - 1) * duration;
    }
    --j;
  }
  return 1; /* nothing with steps before it: reached at once */
}

/* The main loop's side of an underrun (the tick's is load_segment's): from the line's time
 * alone, so that the replies do not depend on how far the tick has got. */
static void check_underrun(swl1_device* d, uint32_t t) {
  if (d->state != SWL1_STATE_SCHEDULE || !underrun_reached(d, t)) return;
  SWL1_CRITICAL_BEGIN();
  /* the tick ramps down when it reaches the segment (or has already) */
  if (d->state == SWL1_STATE_SCHEDULE) d->state = SWL1_STATE_UNDERRUN;
  SWL1_CRITICAL_END();
}

/* Free the slots of the segments that have finished by device time t (and that the tick,
 * which runs ahead of the main loop, has left). */
static void free_finished(swl1_device* d, uint32_t t) {
  uint16_t running;
  SWL1_CRITICAL_BEGIN();
  running = d->mode == MODE_HOLD ? d->segment_count : d->segment_index;
  SWL1_CRITICAL_END();
  while (d->first < d->segment_count && d->first < running) {
    const swl1_segment* s = &d->segments[d->first_slot];
    if (!(s->end_us < t)) break;
    d->base_end_us = s->end_us;
    d->base_position += s->steps;
    d->first_slot = next_slot(d, d->first_slot);
    ++d->first;
  }
}

/* Forget the schedule (Z, X). The tick must not be in mode segment. */
static void clear_schedule(swl1_device* d) {
  d->segment_count = d->schedule_count = d->cleared = d->first = 0;
  d->first_slot = 0;
  d->base_end_us = 0;
  d->base_position = d->received_total = d->schedule_total = 0;
}

/* NULL if executed, else the refusal's reason. */
static const char* execute(swl1_device* d, const message* m, uint32_t now_abs, uint32_t t) {
  piece next;
  switch (m->command) {
    case 'Z':
      SWL1_CRITICAL_BEGIN();
      d->state = SWL1_STATE_IDLE;
      d->mode = MODE_HOLD;
      d->position = d->target = 0;
      d->clock_held = 0;
      d->last_step_t = 0u - d->limits.min_step_interval_us; /* the clock restarts at 0 */
      d->wake_now = 1;
      SWL1_CRITICAL_END();
      clear_schedule(d);
      d->velocity_rate = 0;
      d->velocity_p0_milli = d->held_milli = 0;
      d->velocity_t0 = 0;
      return 0;
    case 'V': {
      int64_t p0;
      uint8_t state = d->state, mode;
      if (state == SWL1_STATE_SCHEDULE || state == SWL1_STATE_UNDERRUN) return "STATE";
      SWL1_CRITICAL_BEGIN();
      mode = d->mode;
      SWL1_CRITICAL_END();
      if (state == SWL1_STATE_WATCHDOG && mode == MODE_RAMP) return "STATE"; /* still ramping down */
      if (m->args[0] < -(int64_t)d->limits.max_millisteps_per_s || m->args[0] > (int64_t)d->limits.max_millisteps_per_s)
        return "RANGE";
      p0 = reference_milli(d, t);          /* 0 from idle */
      if (state == SWL1_STATE_IDLE) t = 0; /* the clock starts */
      d->velocity_p0_milli = p0;
      d->velocity_t0 = t;
      d->velocity_rate = (int32_t)m->args[0];
      plan_velocity(d, p0, t, &next);
      SWL1_CRITICAL_BEGIN();
      if (state == SWL1_STATE_IDLE) {
        d->clock_start = now_abs;
        d->clock_held = 0;
        d->last_tick_t = 0;
      }
      d->state = SWL1_STATE_VELOCITY;
      commit(d, &next);
      SWL1_CRITICAL_END();
      return 0;
    }
    case 'S': {
      /* while a streamed schedule runs, into the slot of a finished segment */
      const int streaming = d->state == SWL1_STATE_SCHEDULE && d->segment_count < d->schedule_count;
      const int64_t end = m->args[1], steps = m->args[2];
      uint32_t previous;
      uint64_t n, duration;
      swl1_segment* s;
      if (d->state != SWL1_STATE_VELOCITY && !streaming) return "STATE";
      if (m->args[0] != (int64_t)d->segment_count) return "ORDER";
      if (streaming) free_finished(d, t);
      if ((uint16_t)(d->segment_count - d->first) >= d->limits.max_segments) return "FULL";
      previous = d->segment_count > d->first ? d->segments[slot_of(d, (uint16_t)(d->segment_count - 1))].end_us
                                             : d->base_end_us;
      if (end <= (int64_t)previous || end > (int64_t)d->limits.max_segment_us) return "RANGE";
      if (steps > 2147483647LL || steps < -2147483647LL) return "RANGE";
      n = (uint64_t)(steps < 0 ? -steps : steps);
      duration = (uint64_t)(end - (int64_t)previous);
      if (n * 1000000000ULL > (uint64_t)d->limits.max_millisteps_per_s * duration) return "RANGE";
      /* the last one completes the schedule: its sum must be E's (bounded by the rates) */
      if (streaming && d->segment_count + 1u == d->schedule_count && d->received_total + steps != d->schedule_total)
        return "COUNT";
      s = &d->segments[slot_of(d, d->segment_count)]; /* a free slot: the tick does not read it */
      s->end_us = (uint32_t)end;
      s->steps = (int32_t)steps;
      s->interval_us = n ? (uint32_t)(duration / n) : 0;
      s->interval_rem = n ? (uint32_t)(duration % n) : 0;
      s->rate_milli = (uint32_t)(n * 1000000000ULL / duration);
      d->received_total += (int32_t)steps;
      SWL1_CRITICAL_BEGIN();
      ++d->segment_count; /* the tick reads segments only once E has been accepted */
      SWL1_CRITICAL_END();
      if (streaming) update_cleared(d);
      return 0;
    }
    case 'E': {
      int64_t total = 0, difference;
      uint8_t k;
      /* a schedule longer than the buffer is streamed: S lines follow E */
      const int streamed = m->args[0] > (int64_t)d->limits.max_segments;
      if (d->state != SWL1_STATE_VELOCITY) return "STATE";
      if (d->segment_count == 0 || (!streamed && m->args[0] != (int64_t)d->segment_count)) return "COUNT";
      for (k = 0; k < d->segment_count; ++k) total += d->segments[k].steps; /* ≤ 32 · 2^31 */
      if (streamed) {
        /* the sum is checked when the last segment arrives; one out of reach never matches */
        const int64_t reach =
            (int64_t)((uint64_t)d->limits.max_millisteps_per_s * d->limits.max_segment_us / 1000000000ULL);
        if (m->args[0] > (int64_t)SWL1_MAX_SCHEDULE_COUNT || m->args[1] > reach || m->args[1] < -reach) return "RANGE";
      } else if (m->args[1] != total) {
        return "COUNT";
      }
      difference = schedule_reference_milli(d, t) - reference_milli(d, t);
      if (difference > 1000 || difference < -1000) return "RANGE";
      d->schedule_count = (uint16_t)m->args[0]; /* the tick reads it only in mode segment */
      d->schedule_total = (int32_t)m->args[1];
      d->received_total = (int32_t)total;
      update_cleared(d);
      if (underrun_reached(d, t)) { /* too few segments to run on from here: the host sends more, then E again */
        d->schedule_count = 0;
        d->cleared = 0; /* the tick is in mode velocity: it reads neither */
        return "COUNT";
      }
      plan_take_over(d, t, &next);
      SWL1_CRITICAL_BEGIN();
      d->state = SWL1_STATE_SCHEDULE;
      commit(d, &next);
      SWL1_CRITICAL_END();
      return 0;
    }
    case 'X': {
      const uint8_t state = d->state;
      if (state == SWL1_STATE_UNDERRUN) { /* stop the ramp now, where the motor is */
        SWL1_CRITICAL_BEGIN();
        d->state = SWL1_STATE_STOPPED;
        d->mode = MODE_HOLD;
        d->target = d->position;
        d->held_milli = (int64_t)d->position * 1000;
        d->wake_now = 1;
        SWL1_CRITICAL_END();
      } else if (state == SWL1_STATE_VELOCITY || state == SWL1_STATE_SCHEDULE) {
        const int64_t held = reference_milli(d, t);
        d->held_milli = held;
        SWL1_CRITICAL_BEGIN();
        d->state = SWL1_STATE_STOPPED;
        d->mode = MODE_HOLD;
        d->target = round_milli(held);
        d->wake_now = 1;
        SWL1_CRITICAL_END();
      } else if (state == SWL1_STATE_WATCHDOG) { /* stop the ramp now; the reason stays */
        SWL1_CRITICAL_BEGIN();
        d->mode = MODE_HOLD;
        d->target = d->position;
        d->wake_now = 1;
        SWL1_CRITICAL_END();
      }
      d->velocity_rate = 0;
      clear_schedule(d); /* the tick holds or ramps: it reads no segment */
      return 0;
    }
  }
  return "SYNTAX";
}

static size_t handle_line(swl1_device* d, uint32_t now_abs, char* out) {
  message m = {0, 0, 0, {0, 0, 0}};
  int readable;
  uint8_t arity, i;
  uint32_t t;
  const char* refused;
  const uint8_t length = d->line_length;
  const int error = parse(d->line, length, &m, &readable);
  if (readable) { /* the host is alive */
    SWL1_CRITICAL_BEGIN();
    d->last_frame_us = now_abs;
    SWL1_CRITICAL_END();
  }
  if (error != PARSE_OK) return reply_nack(out, 0, error == PARSE_CHECKSUM ? "CHECKSUM" : "SYNTAX");
  switch (m.command) {
    case 'Z':
    case 'X':
    case 'Q': arity = 0; break;
    case 'V': arity = 1; break;
    case 'E': arity = 2; break;
    case 'S': arity = 3; break;
    default: return reply_nack(out, m.seq, "SYNTAX");
  }
  if (m.arg_count != arity) return reply_nack(out, m.seq, "SYNTAX");
  if (m.seq == 0) return reply_nack(out, 0, "SEQ");
  t = device_clock(d, now_abs);
  check_underrun(d, t);
  if (m.command == 'Q') {
    size_t at = append_text(out, 0, "P ");
    at = append_u32(out, at, m.seq);
    out[at++] = ' ';
    at = append_u32(out, at, t);
    out[at++] = ' ';
    at = append_i32(out, at, swl1_position(d));
    out[at++] = ' ';
    at = append_u32(out, at, d->state);
    return finish_reply(out, at);
  }
  if (d->have_last && d->last_length == length) { /* a retry of what was just executed */
    for (i = 0; i < length && d->line[i] == d->last_line[i]; ++i) {
    }
    if (i == length) return reply_ack(out, m.seq);
  }
  if (m.command != 'X' && m.command != 'Z' && m.seq <= d->last_seq) return reply_nack(out, m.seq, "SEQ");
  refused = execute(d, &m, now_abs, t);
  if (refused) return reply_nack(out, m.seq, refused);
  for (i = 0; i < length; ++i) d->last_line[i] = d->line[i];
  d->last_length = length;
  d->have_last = 1;
  d->last_seq = m.command == 'Z' ? m.seq : (m.seq > d->last_seq ? m.seq : d->last_seq);
  ++d->lines_executed;
  return reply_ack(out, m.seq);
}

size_t swl1_receive_byte(swl1_device* d, uint8_t byte, uint32_t now_us, char* reply) {
  if (byte != '\n') {
    if (d->line_length < sizeof d->line)
      d->line[d->line_length++] = (char)byte;
    else
      d->line_overflow = 1;
    return 0;
  }
  if (d->line_length > 0 && d->line[d->line_length - 1] == '\r') --d->line_length;
  if (d->line_overflow || d->line_length > SWL1_MAX_LINE) {
    d->line_length = 0;
    d->line_overflow = 0;
    return reply_nack(reply, 0, "SYNTAX"); /* too long: discarded up to its '\n' */
  }
  {
    const size_t n = handle_line(d, now_us, reply);
    d->line_length = 0;
    return n;
  }
}
