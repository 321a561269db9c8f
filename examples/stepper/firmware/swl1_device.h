/* swl1_device.h — the stepper drive's firmware core: the SWL1 receiver (protocol.hpp,
 * README.md), the step generator that follows the position reference, the position
 * counter and the host watchdog. Portable C99 with integer arithmetic only (the AVR's
 * double is 32 bits): the same source is compiled into the ATmega328P firmware
 * (main_avr.c) and into the host-side simulator (../stepper_sim.hpp).
 *
 * Two entry points, one per context:
 *  - swl1_receive_byte() (main loop): one received byte; at '\n' the line is handled
 *    exactly as DeviceModel::handle handles it and the reply is returned;
 *  - swl1_tick() (timer interrupt, every SWL1_TICK_US or at any time on a host): advances
 *    the reference to `now` and says whether to issue a step pulse.
 * The main-loop side changes what the tick reads only inside SWL1_CRITICAL_BEGIN/END
 * (cli/sei on the AVR, nothing on a host).
 *
 * Times: `now_us` is a free-running 32-bit µs counter (it may wrap); the device clock is
 * t = now_us − (now_us at the first V after Z), held at max_segment_us once it gets there.
 *
 * Step generation. The reference r(t) is the DeviceModel's (a V's line, the schedule's
 * knots (end_us_k, Σ steps)); the step generator issues a step whenever the reference
 * crosses a half-integer (the motor is at round(r)). The crossing times are exact
 * rationals, advanced by a DDA (whole µs + a remainder over a per-piece denominator),
 * so rounding never accumulates: the error of a step is the tick's quantisation. While
 * a piece runs the motor never steps against its direction (when E takes over a
 * fraction of a step behind, the motor waits for the schedule instead of stepping
 * back), and two pulses are never closer than min_step_interval_us.
 *
 * Watchdog (an extension of SWL1): during a move (a V with a non-zero rate, or a
 * schedule not yet finished), if no line with a valid CRC has arrived for more than
 * watchdog_us, the drive decelerates to rest at decel (steps/s²) and then holds;
 * Q reports state 4 (SWL1_STATE_WATCHDOG) from then on, until X, Z or a new V.
 *
 * Streamed schedules (protocol.hpp): an E whose count exceeds max_segments makes the
 * buffer a ring of max_segments slots; later S lines fill the slots of finished segments.
 * The tick enters a segment only once it is *cleared*: received, and followed by received
 * segments that reach at least its stopping distance (rate² / 2·decel, + 1 step) beyond its
 * end, so that the deceleration ramp from its rate always ends inside what the host sent.
 * Reaching a segment that is not cleared is an underrun: the same ramp as the watchdog's
 * from the rate of the segment just finished, then hold; Q reports state 5
 * (SWL1_STATE_UNDERRUN) until X (state 3), or Z. */
#ifndef SWL1_DEVICE_H
#define SWL1_DEVICE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__AVR__) && !defined(SWL1_CRITICAL_BEGIN)
#include <avr/interrupt.h>
#include <avr/io.h>
/* interrupts off, restored as they were */
#define SWL1_CRITICAL_BEGIN()        \
  do {                               \
    const uint8_t swl1_sreg_ = SREG; \
  cli()
#define SWL1_CRITICAL_END() \
  SREG = swl1_sreg_;        \
  }                         \
  while (0)
#endif
#ifndef SWL1_CRITICAL_BEGIN
#define SWL1_CRITICAL_BEGIN() \
  do {                        \
  } while (0)
#define SWL1_CRITICAL_END() \
  do {                      \
  } while (0)
#endif

#define SWL1_MAX_LINE 80         /* bytes before "\n" / "\r\n" */
#define SWL1_MAX_REPLY 48        /* the longest reply, "P <u32> <t> <pos> <state>*CCCC\n", is 44 */
#define SWL1_SEGMENT_CAPACITY 32 /* the schedule buffer; limits.max_segments ≤ this */

/* The longest streamed schedule (E's count): absolute segment indices are 16 bits. */
#define SWL1_MAX_SCHEDULE_COUNT 65535u

/* Q's state field: DeviceModel's 0–3 and 5, and 4 for a stop by the watchdog. */
enum swl1_state {
  SWL1_STATE_IDLE = 0,
  SWL1_STATE_VELOCITY = 1,
  SWL1_STATE_SCHEDULE = 2,
  SWL1_STATE_STOPPED = 3,
  SWL1_STATE_WATCHDOG = 4,
  SWL1_STATE_UNDERRUN = 5 /* a streamed schedule reached a segment it had not been sent in time */
};

/* swl1_tick's result. */
#define SWL1_STEP 1u         /* issue one step pulse now */
#define SWL1_DIR_NEGATIVE 2u /* the DIR pin's level: set every tick; a step follows a change one tick later */

/* Field order: what the tick reads first (an AVR reaches 64 bytes from a pointer in one
 * instruction). */
typedef struct swl1_limits {
  uint32_t max_segment_us;                /* the device clock's range: end_us ≤ this (1 h) */
  uint32_t watchdog_us;                   /* host silence that stops a move (200 ms); 0: no watchdog */
  uint32_t min_step_interval_us;          /* no two pulses closer: 1e9 / max_millisteps_per_s − one tick (308) */
  uint32_t decel_millisteps_per_s_per_us; /* the watchdog's (and underrun's) deceleration: 10 = 10 000 steps/s² */
  uint32_t max_millisteps_per_s; /* |V| ≤ this, every segment's |steps|·1e9 ≤ this·duration_us (3000 steps/s) */
  uint8_t max_segments;          /* 1 … SWL1_SEGMENT_CAPACITY */
} swl1_limits;

/* The defaults of DriveLimits (protocol.hpp), a 200 ms watchdog, 10 000 steps/s² (1 m/s² on
 * the 10 steps/mm rig), and pulses at least 1/3000 s less a 25 µs tick apart. */
swl1_limits swl1_default_limits(void);

typedef struct swl1_segment {
  uint32_t end_us;       /* from the clock start */
  int32_t steps;         /* signed */
  uint32_t interval_us;  /* duration / |steps| (whole µs; 0 if steps = 0) */
  uint32_t interval_rem; /* duration % |steps| */
  uint32_t rate_milli;   /* |steps|·1e9 / duration: millisteps/s, for the watchdog's ramp */
} swl1_segment;

typedef struct swl1_device {
  /* --- the tick's (written by the main loop only inside a critical section), hottest first */
  volatile uint8_t state;
  uint8_t mode;              /* what the tick executes: hold, velocity, segment, ramp down */
  volatile uint8_t wake_now; /* the main loop changed what the tick executes */
  uint8_t clock_held;        /* the clock reached max_segment_us */
  int8_t direction;          /* of the running piece: +1 / −1 */
  uint8_t dir_negative;      /* the DIR pin */
  uint8_t segment_slot;      /* the running segment's slot in the ring (mode segment) */
  uint32_t wake_us;          /* now_us before which swl1_tick has nothing to do (swl1_tick_due) */
  uint32_t clock_start;      /* now_us at the clock start */
  int32_t position;          /* steps issued since Z */
  int32_t target;            /* round(reference) as far as the tick has advanced it */
  uint32_t next_us;          /* device clock of the next half-step crossing */
  uint32_t next_frac;        /* … + next_frac / denominator µs */
  uint32_t denominator;
  uint32_t increment_us; /* between crossings: increment_us + increment_frac / denominator */
  uint32_t increment_frac;
  uint32_t last_step_t;   /* device clock of the last pulse */
  uint32_t last_frame_us; /* now_us of the last line with a valid CRC */
  int32_t segment_done;   /* crossings of it so far */
  swl1_limits limits;
  uint32_t ramp_rate;   /* watchdog ramp: millisteps/s */
  uint32_t ramp_phase;  /* nanosteps toward the next step */
  uint32_t last_tick_t; /* device clock of the previous tick (the ramp's) */
  uint32_t watchdog_stops;
  uint32_t underrun_stops;
  uint16_t segment_index; /* the running segment, absolute (read at the knots: kept out of the first 64 bytes) */
  /* --- the receiver's (main loop only; the tick reads the counts once E is accepted) */
  uint16_t segment_count;  /* segments received (absolute: first + those held) */
  uint16_t schedule_count; /* E's count (0 before E) */
  uint16_t cleared;        /* segments the tick may enter (see the file comment) */
  uint16_t first;          /* the oldest segment held; those before it are finished and freed */
  uint8_t first_slot;      /* … its slot */
  uint32_t base_end_us;    /* end_us of segment first − 1 (0 if first is 0) */
  int32_t base_position;   /* Σ steps of the segments before first */
  int32_t received_total;  /* Σ steps of the segments received */
  int32_t schedule_total;  /* E's total */
  uint8_t line_length;
  uint8_t line_overflow;
  uint8_t last_length;
  uint8_t have_last;
  uint32_t last_seq;
  int32_t velocity_rate; /* millisteps/s, signed */
  uint32_t velocity_t0;
  int64_t velocity_p0_milli; /* under V: r(t) = p0 + rate·(t − t0), in millisteps */
  int64_t held_milli;        /* the reference after X */
  uint32_t lines_executed;
  swl1_segment segments[SWL1_SEGMENT_CAPACITY];
  char line[SWL1_MAX_LINE + 1]; /* + a '\r' before the '\n' */
  char last_line[SWL1_MAX_LINE];
} swl1_device;

/* 0 if the limits are usable, else −1 (max_segments outside 1 … capacity, a zero rate or
 * clock range, or max_millisteps_per_s · max_segment_us ≥ 2^31 · 1e9: positions must fit
 * 32 bits). */
int swl1_init(swl1_device* device, const swl1_limits* limits);

/* One received byte at now_us (for '\n': when it arrived). At the end of a line the reply
 * ("A …", "N …" or "P …" with its CRC and '\n') is written to reply (≥ SWL1_MAX_REPLY
 * bytes, NUL-terminated) and its length returned; otherwise 0. */
size_t swl1_receive_byte(swl1_device* device, uint8_t byte, uint32_t now_us, char* reply);

/* Advance to now_us (non-decreasing) and return SWL1_STEP and/or SWL1_DIR_NEGATIVE. At
 * most one step per call. Call it at every timer tick for which swl1_tick_due() is true
 * (calling it more often changes nothing). */
uint8_t swl1_tick(swl1_device* device, uint32_t now_us);

/* Whether swl1_tick has anything to do at now_us: the next crossing, a pending step, the
 * ramp, the watchdog's or the clock's deadline, or a line just executed. The interrupt's
 * fast path (a few cycles instead of a call). */
static inline int swl1_tick_due(const swl1_device* device, uint32_t now_us) {
  return device->wake_now || (int32_t)(now_us - device->wake_us) >= 0;
}

/* Steps issued since Z (read atomically by the caller on an 8-bit machine). */
int32_t swl1_position(const swl1_device* device);
uint8_t swl1_state(const swl1_device* device);
/* The reference's velocity at now_us, millisteps/s (signed; 0 while it holds): the running
 * V, segment (found from the clock, so it changes at the knot) or watchdog ramp; *since is
 * the device clock from which it holds. Host-side plant models use it; the firmware does not. */
int32_t swl1_reference_rate(const swl1_device* device, uint32_t now_us, uint32_t* since);

/* CRC-16/CCITT-FALSE (protocol.hpp's checksum). */
uint16_t swl1_checksum(const char* bytes, size_t length);

#ifdef __cplusplus
}
#endif
#endif
