#pragma once
// The firmware image (main_avr.c + swl1_device.c built with avr-gcc) on a simulated
// ATmega328P at 16 MHz (simavr): the host's bytes go into USART0, its replies come out of
// it, and every rising edge of PD2 (STEP) is logged with its simulated time and the level
// of PD3 (DIR). Time is simavr's cycle counter / 16.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <stdexcept>
#include <string>

#include "avr_ioport.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_interrupts.h"
#include "sim_irq.h"
#include "stepper/stepper_sim.hpp"

namespace stepper_simavr {

class AvrDrive : public swayless::stepper::SimulatedDrive {
 public:
  static constexpr std::uint32_t frequency = 16000000;
  static constexpr int usart_rx_vector = 18;      // ATmega328P: USART_RX_vect
  static constexpr int timer1_compa_vector = 11;  // TIMER1_COMPA_vect
  static constexpr double boot_us = 2000;

  explicit AvrDrive(const std::string& elf) {
    elf_firmware_t f;
    std::memset(&f, 0, sizeof f);
    if (elf_read_firmware(elf.c_str(), &f) != 0) throw std::runtime_error("AvrDrive: cannot read " + elf);
    std::strcpy(f.mmcu, "atmega328p");
    f.frequency = frequency;
    avr_ = avr_make_mcu_by_name(f.mmcu);
    if (!avr_) throw std::runtime_error("AvrDrive: simavr has no atmega328p");
    avr_init(avr_);
    avr_load_firmware(avr_, &f);
    avr_->frequency = frequency;
    avr_->sleep = [](avr_t*, avr_cycle_count_t) {};  // a sleeping core skips ahead (no real-time usleep)
    std::uint32_t flags = 0;
    avr_ioctl(avr_, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~static_cast<std::uint32_t>(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
    avr_ioctl(avr_, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);

    for (avr_io_t* io = avr_->io_port; io; io = io->next)
      if (io->kind && std::strcmp(io->kind, "uart") == 0 && !uart_) uart_ = reinterpret_cast<avr_uart_t*>(io);
    if (!uart_) throw std::runtime_error("AvrDrive: no UART");
    uart_input_ = avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), &AvrDrive::on_tx, this);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), &AvrDrive::on_xon, this);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), &AvrDrive::on_xoff,
                            this);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ('D'), 2), &AvrDrive::on_step, this);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ('D'), 3), &AvrDrive::on_dir, this);
    avr_irq_register_notify(avr_get_interrupt_irq(avr_, usart_rx_vector) + AVR_INT_IRQ_RUNNING, &AvrDrive::on_rx_isr,
                            this);
    avr_irq_register_notify(avr_get_interrupt_irq(avr_, timer1_compa_vector) + AVR_INT_IRQ_RUNNING,
                            &AvrDrive::on_tick_isr, this);
    advance_to(boot_us);  // main() has set up the UART: no byte goes into a disabled receiver
  }
  ~AvrDrive() override { avr_terminate(avr_); }
  AvrDrive(const AvrDrive&) = delete;
  AvrDrive& operator=(const AvrDrive&) = delete;

  double now_us() const override { return static_cast<double>(avr_->cycle) * 1e6 / frequency; }

  /// The tick interrupt's longest run and its share of the CPU (cycles from the entry to the
  /// reti of the outermost one, so including the ticks and bytes it let in meanwhile).
  std::uint64_t longest_tick_cycles() const noexcept { return longest_tick_; }
  double tick_load() const noexcept {
    return avr_->cycle ? static_cast<double>(tick_cycles_) / static_cast<double>(avr_->cycle) : 0;
  }
  std::uint64_t ticks() const noexcept { return tick_count_; }
  /// The simulated core (its RAM, registers, cycle counter), for a test that looks inside.
  avr_t* avr() const noexcept { return avr_; }

 protected:
  void run_until(double t_us) override {
    const avr_cycle_count_t end = static_cast<avr_cycle_count_t>(std::ceil(t_us * 1e-6 * frequency));
    while (avr_->cycle < end) {
      // a byte goes into the UART one byte time before it is due (the UART takes that long)
      while (xon_ && !to_device_.empty() && to_device_.front().t_us - byte_us() <= now_us()) {
        const std::uint8_t b = to_device_.front().byte;
        to_device_.pop_front();
        avr_raise_irq(uart_input_, b);
      }
      const int state = avr_run(avr_);
      if (state == cpu_Done || state == cpu_Crashed) throw std::runtime_error("AvrDrive: the core stopped");
    }
  }

 private:
  static void on_tx(avr_irq_t*, std::uint32_t value, void* self) {
    auto* d = static_cast<AvrDrive*>(self);
    d->device_sent(static_cast<std::uint8_t>(value), d->now_us());
  }
  static void on_xon(avr_irq_t*, std::uint32_t, void* self) { static_cast<AvrDrive*>(self)->xon_ = true; }
  static void on_xoff(avr_irq_t*, std::uint32_t, void* self) { static_cast<AvrDrive*>(self)->xon_ = false; }
  static void on_step(avr_irq_t* irq, std::uint32_t value, void* self) {
    auto* d = static_cast<AvrDrive*>(self);
    if (value && !(irq->value)) d->device_stepped(d->now_us(), d->dir_high_ ? -1 : 1);
  }
  static void on_dir(avr_irq_t*, std::uint32_t value, void* self) {
    static_cast<AvrDrive*>(self)->dir_high_ = value != 0;
  }
  /// The receive interrupt starts: it is about to read the byte at the head of the UART's FIFO.
  static void on_rx_isr(avr_irq_t*, std::uint32_t value, void* self) {
    auto* d = static_cast<AvrDrive*>(self);
    const uart_fifo_t& fifo = d->uart_->input;
    if (!value || fifo.read == fifo.write) return;
    d->device_received(static_cast<std::uint8_t>(fifo.buffer[fifo.read] & 0xFF), d->now_us());
  }
  static void on_tick_isr(avr_irq_t*, std::uint32_t value, void* self) {
    auto* d = static_cast<AvrDrive*>(self);
    if (value) {  // the tick's interrupt nests (it enables interrupts while deciding): outermost only
      if (d->tick_depth_++ == 0) d->tick_start_ = d->avr_->cycle;
      ++d->tick_count_;
    } else if (d->tick_depth_ > 0 && --d->tick_depth_ == 0) {
      const std::uint64_t c = d->avr_->cycle - d->tick_start_;
      d->tick_cycles_ += c;
      if (c > d->longest_tick_) d->longest_tick_ = c;
    }
  }

  avr_t* avr_ = nullptr;
  avr_irq_t* uart_input_ = nullptr;
  bool xon_ = true;
  bool dir_high_ = false;
  avr_uart_t* uart_ = nullptr;
  std::uint64_t tick_start_ = 0, tick_cycles_ = 0, longest_tick_ = 0, tick_count_ = 0;
  int tick_depth_ = 0;
};

}  // namespace stepper_simavr
