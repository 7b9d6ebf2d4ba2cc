// Vector table and reset for the STM32F405/415: FPU on, .data copied, .bss zeroed, the stack
// painted (for its high-water mark), static constructors run, then main(). A fault ends a self-test
// image with its name on the semihosting console and a failing exit.
#include <cstdint>
#include <cstring>

#include "board.hpp"
#include "semihosting.hpp"

extern "C" {
extern std::uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack, _stack_bottom;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int app_main();  // the image's program (main itself may not be called in ISO C++)
void reset_handler();
}

namespace {

constexpr std::uint32_t kPaint = 0x5AFEC0DE;

volatile std::uint32_t& reg(std::uint32_t address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

[[noreturn]] void fault(const char* what) {
  swarm::mcu::semihosting::write(what);
  swarm::mcu::semihosting::exit(false);
}

extern "C" void nmi_handler() { fault("fault: NMI\n"); }
extern "C" void hard_fault_handler() { fault("fault: hard fault\n"); }
extern "C" void mem_manage_handler() { fault("fault: memory management\n"); }
extern "C" void bus_fault_handler() { fault("fault: bus fault\n"); }
extern "C" void usage_fault_handler() { fault("fault: usage fault\n"); }
extern "C" void unexpected_handler() { fault("fault: unexpected interrupt\n"); }

using Handler = void (*)();

}  // namespace

// Peripheral interrupts a driver may claim by defining the handler (usart.cpp does).
extern "C" void usart1_irq() __attribute__((weak, alias("unexpected_handler")));

// Initial stack pointer and the 15 system exceptions (reset .. SysTick), then the part's 82
// peripheral interrupts (the linker script keeps the two tables together, in this order); only
// those a driver claims have a handler of their own.
__attribute__((section(".isr_vector"), used)) const Handler kVectors[16] = {
    reinterpret_cast<Handler>(&_estack),
    reset_handler,
    nmi_handler,
    hard_fault_handler,
    mem_manage_handler,
    bus_fault_handler,
    usage_fault_handler,
    nullptr, nullptr, nullptr, nullptr,
    unexpected_handler,  // SVCall
    unexpected_handler,  // debug monitor
    nullptr,
    unexpected_handler,  // PendSV
    unexpected_handler,  // SysTick
};

namespace {

constexpr int kIrqs = 82;
constexpr int kUsart1Irq = 37;

struct IrqTable {
  Handler entries[kIrqs];
};

constexpr IrqTable make_irq_table() {
  IrqTable t{};
  for (int i = 0; i < kIrqs; ++i) t.entries[i] = unexpected_handler;
  t.entries[kUsart1Irq] = usart1_irq;
  return t;
}

}  // namespace

__attribute__((section(".isr_vector.irq"), used)) const IrqTable kIrqVectors = make_irq_table();

extern "C" void reset_handler() {
  // CP10 and CP11 full access (SCB->CPACR), before any floating-point instruction.
  reg(0xE000ED88) |= 0xFu << 20;
  asm volatile("dsb\n isb" ::: "memory");
  std::memcpy(&_sdata, &_sidata, static_cast<std::size_t>(&_edata - &_sdata) * 4);
  std::memset(&_sbss, 0, static_cast<std::size_t>(&_ebss - &_sbss) * 4);
  std::uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = &_stack_bottom; p < sp - 16; ++p) *p = kPaint;
  for (auto f = __init_array_start; f != __init_array_end; ++f) (*f)();
  swarm::mcu::semihosting::exit(app_main() == 0);
}

namespace swarm::mcu {

void SysTick::start_free_running() {
  reg(0xE000E010) = 0;       // SYST_CSR: off
  reg(0xE000E014) = kMask;   // SYST_RVR
  reg(0xE000E018) = 0;       // SYST_CVR: any write clears it
  reg(0xE000E010) = 0b101;   // processor clock, no interrupt, enabled
}

std::uint32_t SysTick::now() { return reg(0xE000E018) & kMask; }

std::uint32_t stack_untouched() {
  std::uint32_t n = 0;
  for (const std::uint32_t* p = &_stack_bottom; p < &_estack && *p == kPaint; ++p) n += 4;
  return n;
}

std::uint32_t stack_size() {
  return static_cast<std::uint32_t>(&_estack - &_stack_bottom) * 4;
}

}  // namespace swarm::mcu
