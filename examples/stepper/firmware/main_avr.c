/* main_avr.c — the SWL1 stepper drive on an ATmega328P at 16 MHz (Arduino Nano class) with a
 * step/dir driver (A4988, DRV8825, TMC2208 in step/dir mode, …):
 *
 *   PD2 (Nano D2)  STEP   a 25 µs high pulse per step, on the tick nearest the step's time
 *   PD3 (Nano D3)  DIR    high: negative steps; set at least one tick before a step
 *   PD0/PD1        RX/TX  the host's serial line, 115200 baud 8N1 (U2X, UBRR 16)
 *
 * Timer1 free-runs at 16 MHz / 8 and its compare match A (OCR1A += 50) interrupts every
 * 25 µs: the tick that advances the device clock (from the counter, so a late interrupt
 * loses no time), puts out a step pulse decided six ticks before, and, when swl1_tick_due,
 * runs swl1_tick (the step generator and the watchdog) for the tick six ahead with
 * interrupts enabled (see the tick's comment). The UART's receive interrupt queues bytes (and the time of every '\n',
 * to 0.5 µs, from TCNT1) for the main loop, which feeds them to swl1_receive_byte and queues the replies for the
 * transmit interrupt; it sleeps (idle mode) when there is nothing to do. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <stdint.h>

#include "swl1_device.h"

#define TICK_US 25u
#define TIMER_COUNTS_PER_US 2u /* 16 MHz / 8 */
#define TICK_COUNTS (TICK_US * TIMER_COUNTS_PER_US)
#define LOOKAHEAD_TICKS 6u /* a step is decided 150 µs before its pulse (deciding takes up to ~125 µs) */
#define RX_SIZE 128u       /* powers of two */
#define NEWLINE_SIZE 16u
#define TX_SIZE 64u

#define STEP_BIT (1u << PD2)
#define DIR_BIT (1u << PD3)

static swl1_device device;
static volatile uint32_t now_us;           /* the last tick's time */
static volatile uint16_t last_tick_counts; /* … in TCNT1 counts */

static volatile uint8_t rx_buffer[RX_SIZE];
static volatile uint8_t rx_head, rx_tail;
static volatile uint32_t newline_us[NEWLINE_SIZE];
static volatile uint8_t newline_head, newline_tail;
static volatile uint8_t tx_buffer[TX_SIZE];
static volatile uint8_t tx_head, tx_tail;

/* The tick. A step is decided LOOKAHEAD_TICKS ahead and its pulse goes out on the tick
 * it was decided for, a fixed few cycles after that tick's compare match: a tick that moves
 * the step generator takes 40–125 µs on this chip, so the deciding runs with interrupts
 * enabled, and the ticks arriving meanwhile (or received bytes) are served; such a tick
 * only sets the pins and the clock. */
ISR(TIMER1_COMPA_vect) {
  static volatile uint8_t busy, step_pending, pulse_high, dir_negative;
  static volatile uint16_t step_at; /* TCNT1 counts of the tick that carries the pending pulse */
  const uint16_t scheduled = OCR1A; /* this tick's time, in timer counts */
  const uint16_t elapsed = (uint16_t)(scheduled - last_tick_counts);
  uint16_t next = (uint16_t)(scheduled + TICK_COUNTS);
  uint32_t t;
  if (step_pending && (int16_t)(scheduled - step_at) >= 0) {
    PORTD |= STEP_BIT;
    step_pending = 0;
    pulse_high = 1;
  } else if (pulse_high) {
    PORTD &= (uint8_t)~STEP_BIT; /* a pulse lasts one tick */
    pulse_high = 0;
  }
  if (!step_pending) { /* DIR changes between pulses (the core changes it a tick before a step) */
    if (dir_negative)
      PORTD |= DIR_BIT;
    else
      PORTD &= (uint8_t)~DIR_BIT;
  }
  /* the clock follows the hardware counter, so a late tick delays, but never loses, time */
  t = now_us + elapsed / TIMER_COUNTS_PER_US;
  now_us = t;
  last_tick_counts = scheduled;
  while ((int16_t)(next - TCNT1) < 4) next = (uint16_t)(next + TICK_COUNTS); /* skip ticks already past */
  OCR1A = next;
  if (busy) return; /* we interrupted a tick that is still deciding */
  busy = 1;
  sei();
  /* every crossing up to half a tick after the tick LOOKAHEAD_TICKS ahead, so a pulse lands
   * on the tick nearest its time (within ±12.5 µs) */
  t += LOOKAHEAD_TICKS * TICK_US + TICK_US / 2;
  if (swl1_tick_due(&device, t)) {
    const uint8_t out = swl1_tick(&device, t);
    dir_negative = out & SWL1_DIR_NEGATIVE;
    if (out & SWL1_STEP) {
      cli();
      step_at = (uint16_t)(scheduled + LOOKAHEAD_TICKS * TICK_COUNTS);
      step_pending = 1;
    }
  }
  cli();
  busy = 0;
}

ISR(USART_RX_vect) {
  const uint8_t byte = UDR0;
  const uint8_t next = (uint8_t)((rx_head + 1u) & (RX_SIZE - 1u));
  if (next == rx_tail) return; /* full: the byte is lost (the line's CRC fails) */
  if (byte == '\n') {
    /* now_us is the last tick's; TCNT1 has counted on since (past a pending tick, too) */
    const uint16_t counts = (uint16_t)(TCNT1 - last_tick_counts);
    const uint8_t next_newline = (uint8_t)((newline_head + 1u) & (NEWLINE_SIZE - 1u));
    if (next_newline == newline_tail) return;
    newline_us[newline_head] = now_us + counts / TIMER_COUNTS_PER_US;
    newline_head = next_newline;
  }
  rx_buffer[rx_head] = byte;
  rx_head = next;
}

ISR(USART_UDRE_vect) {
  if (tx_head != tx_tail) {
    UDR0 = tx_buffer[tx_tail];
    tx_tail = (uint8_t)((tx_tail + 1u) & (TX_SIZE - 1u));
  } else {
    UCSR0B &= (uint8_t) ~(1u << UDRIE0);
  }
}

static void transmit(uint8_t byte) {
  const uint8_t next = (uint8_t)((tx_head + 1u) & (TX_SIZE - 1u));
  while (next == tx_tail) {
  }
  tx_buffer[tx_head] = byte;
  tx_head = next;
  UCSR0B |= (uint8_t)(1u << UDRIE0);
}

int main(void) {
  static char reply[SWL1_MAX_REPLY];
  const swl1_limits limits = swl1_default_limits();
  swl1_init(&device, &limits);

  DDRD |= STEP_BIT | DIR_BIT;
  PORTD &= (uint8_t) ~(STEP_BIT | DIR_BIT);

  UCSR0A = 1u << U2X0; /* 115200 baud: 16 MHz / (8 · 17), 2.1 % fast */
  UBRR0 = 16;
  UCSR0C = (1u << UCSZ01) | (1u << UCSZ00); /* 8N1 */
  UCSR0B = (1u << RXEN0) | (1u << TXEN0) | (1u << RXCIE0);

  TCCR1A = 0;
  TCCR1B = 1u << CS11; /* normal mode, clk/8: TCNT1 free-runs at 2 MHz */
  last_tick_counts = TCNT1;
  OCR1A = (uint16_t)(last_tick_counts + TICK_COUNTS);
  TIMSK1 = 1u << OCIE1A;

  set_sleep_mode(SLEEP_MODE_IDLE);
  sei();
  for (;;) {
    uint8_t byte;
    uint32_t at = 0;
    size_t n, i;
    cli();
    if (rx_head == rx_tail) { /* nothing to do: sleep until an interrupt (sei; sleep is atomic) */
      sleep_enable();
      sei();
      sleep_cpu();
      sleep_disable();
      continue;
    }
    sei();
    byte = rx_buffer[rx_tail];
    if (byte == '\n') {
      at = newline_us[newline_tail];
      newline_tail = (uint8_t)((newline_tail + 1u) & (NEWLINE_SIZE - 1u));
    }
    rx_tail = (uint8_t)((rx_tail + 1u) & (RX_SIZE - 1u));
    n = swl1_receive_byte(&device, byte, at, reply);
    for (i = 0; i < n; ++i) transmit((uint8_t)reply[i]);
  }
}
