#include "usart.hpp"

#include "board.hpp"

namespace swarm::mcu {
namespace {

constexpr std::uint32_t kUsart1 = 0x40011000;
constexpr std::uint32_t kSr = 0x00, kDr = 0x04, kBrr = 0x08, kCr1 = 0x0C;
constexpr std::uint32_t kSrRxne = 1u << 5, kSrTxe = 1u << 7, kSrOre = 1u << 3;
constexpr std::uint32_t kCr1Ue = 1u << 13, kCr1Rxneie = 1u << 5, kCr1Te = 1u << 3, kCr1Re = 1u << 2;
constexpr std::uint32_t kRccApb2enr = 0x40023844, kApb2Usart1 = 1u << 4;
constexpr std::uint32_t kNvicIser1 = 0xE000E104, kNvicIcer1 = 0xE000E184;
constexpr std::uint32_t kUsart1Irq = 37;

}  // namespace

ByteRing<256> Usart::rx_;
volatile std::uint32_t Usart::hardware_overruns_ = 0;
volatile std::uint32_t Usart::pauses_ = 0;
volatile bool Usart::paused_ = false;

bool Usart::read(std::uint8_t& b) {
  if (!rx_.pop(b)) return false;
  if (paused_) {
    // The interrupt is masked, so it cannot touch CR1 meanwhile.
    paused_ = false;
    reg(kUsart1 + kCr1) = reg(kUsart1 + kCr1) | kCr1Rxneie;
    reg(kNvicIser1) = 1u << (kUsart1Irq - 32);
  }
  return true;
}

void Usart::start_usart1(std::uint32_t baud) {
  reg(kRccApb2enr) |= kApb2Usart1;
  // 16x oversampling: BRR is the APB clock over the baud rate (mantissa.fraction).
  reg(kUsart1 + kBrr) = (clocks().apb2_hz + baud / 2) / baud;
  reg(kUsart1 + kCr1) = kCr1Ue | kCr1Te | kCr1Re | kCr1Rxneie;
  reg(kNvicIser1) = 1u << (kUsart1Irq - 32);
}

void Usart::write(const std::uint8_t* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    while ((reg(kUsart1 + kSr) & kSrTxe) == 0) {
    }
    reg(kUsart1 + kDr) = data[i];
  }
}

void Usart::on_interrupt() {
  const std::uint32_t sr = reg(kUsart1 + kSr);
  if ((sr & kSrOre) != 0) hardware_overruns_ = hardware_overruns_ + 1;
  if ((sr & (kSrRxne | kSrOre)) == 0) return;
  if (rx_.full()) {
    // Leave the byte in DR and mask this interrupt until read() makes room: at the USART and at
    // the NVIC too, because QEMU's model keeps its interrupt line raised when RXNEIE is cleared
    // (the part lowers it), which would re-enter this handler for ever.
    paused_ = true;
    pauses_ = pauses_ + 1;
    reg(kUsart1 + kCr1) = reg(kUsart1 + kCr1) & ~kCr1Rxneie;
    reg(kNvicIcer1) = 1u << (kUsart1Irq - 32);
    asm volatile("dsb\n isb" ::: "memory");
    return;
  }
  // Reading DR after SR clears RXNE and ORE.
  rx_.push(static_cast<std::uint8_t>(reg(kUsart1 + kDr) & 0xFF));
}

}  // namespace swarm::mcu

extern "C" void usart1_irq() { swarm::mcu::Usart::on_interrupt(); }
