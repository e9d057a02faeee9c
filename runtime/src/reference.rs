//! The reference model (RM2.x): what the modules see of the raw readings.
//!
//! Every step the model ingests the [`Readings`] and produces a [`Perception`]:
//! - proximity: Σ polar(valueᵢ, angleᵢ) over the 8 sensors, length capped at 1;
//! - light: the direction of Σ polar(valueᵢ, angleᵢ), with the length of sensor 7's value alone
//!   (the reference's loop overwrites the value on each iteration; kept, see docs/semantics.md);
//! - ground: 0 (black), 0.5 (gray) or 1 (white) by majority over the last 5 readings of the 3
//!   sensors: black if more than 10 of the 15 values are < 0.03, else white if more than 10 are
//!   > 0.85, else gray;
//! - range-and-bearing: own packets dropped; one packet per sender this step (a later packet
//!   replaces an earlier one; a new sender's packet counts only if its bearing is not exactly 0);
//!   n = senders kept this step; kept packets enter a buffer where they stay 11 steps (this one
//!   and the next 10); V, b(h) and V_h are computed over the buffer, V and V_h over packets with
//!   a range > 0 only.

use fsm_format::Method;
use hal::sensors::PROXIMITY_ANGLES_RAD;
use hal::{Readings, Sensing};

use crate::vector::Vec2;

/// Steps a received packet stays in the message buffer.
pub const BUFFER_STEPS: usize = 11;

/// Ground readings kept by the floor filter.
pub const GROUND_WINDOW: usize = 5;

/// Largest message id of any method (h ≤ 7).
pub const MAX_MESSAGES: usize = 7;

/// Counts and directions of buffered packets carrying one message.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MessageStats {
    /// b(h): buffered packets (not distinct robots) carrying the message.
    pub count: u32,
    /// V_h with α = 1: Σ polar(1 / (1 + range_cm), bearing) over those with range > 0.
    pub vector: Vec2,
}

/// What the modules perceive in one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Perception {
    /// Proximity vector, length ≤ 1, pointing at the obstacle.
    pub proximity: Vec2,
    /// Light vector, pointing at the light.
    pub light: Vec2,
    /// Filtered floor colour: 0 black, 0.5 gray, 1 white.
    pub ground: f64,
    /// n: distinct neighbours heard this step.
    pub neighbours: u32,
    /// V with α = 1: Σ polar(1 / (1 + range_cm), bearing) over buffered packets with range > 0.
    pub attraction: Vec2,
    /// Index h − 1: b(h) and V_h of message h.
    pub messages: [MessageStats; MAX_MESSAGES],
}

impl Perception {
    /// b(h) and V_h of message `h` (1-based); zero for h = 0 or beyond the method's messages.
    pub fn message(&self, h: u8) -> MessageStats {
        match usize::from(h) {
            h @ 1..=MAX_MESSAGES => self.messages[h - 1],
            _ => MessageStats::default(),
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Kept {
    sender: u8,
    range_cm: f64,
    bearing_rad: f64,
    message: u8,
}

/// Aggregates of the packets kept in one step (or, summed, in the whole buffer).
#[derive(Debug, Clone, Copy, Default)]
struct Slot {
    packets: u32,
    attraction: Vec2,
    messages: [MessageStats; MAX_MESSAGES],
}

impl Slot {
    /// Adds `other`'s packets (only the first `messages` message ids are tracked).
    fn add(&mut self, other: &Slot, messages: usize) {
        self.packets += other.packets;
        self.attraction += other.attraction;
        for (total, m) in self.messages[..messages].iter_mut().zip(&other.messages) {
            total.count += m.count;
            total.vector += m.vector;
        }
    }

    /// Back to no packets (only the first `messages` ids are ever used).
    fn clear(&mut self, messages: usize) {
        self.packets = 0;
        self.attraction = Vec2::ZERO;
        self.messages[..messages].fill(MessageStats::default());
    }

    /// Removes `other`'s packets, previously added.
    fn remove(&mut self, other: &Slot, messages: usize) {
        self.packets -= other.packets;
        self.attraction = self.attraction - other.attraction;
        for (total, m) in self.messages[..messages].iter_mut().zip(&other.messages) {
            total.count -= m.count;
            // A message none of whose packets is left has no vector, whatever the rounding.
            total.vector = if total.count == 0 { Vec2::ZERO } else { total.vector - m.vector };
        }
    }
}

/// One robot's reference model (RM2.x) at work: turns each step's readings into the
/// [`Perception`] the modules see, keeping the floor and message buffers between steps.
#[derive(Debug, Clone)]
pub struct Perceiver {
    own_id: u8,
    /// The method's number of messages (2^ℓ − 1): only these are counted.
    messages: usize,
    /// Unit vectors at the sensors' reported angles.
    sensor_axes: [Vec2; 8],
    /// Payload byte → message id h (0 = none or not one of the method's).
    message_of_byte: [u8; 256],
    /// (black, white) counts of the last readings; empty slots count (0, 0).
    ground: [(u8, u8); GROUND_WINDOW],
    ground_next: usize,
    ground_black: u8,
    ground_white: u8,
    slots: [Slot; BUFFER_STEPS],
    /// Σ of the slots, kept up to date as slots enter and leave (a message's vector reset to
    /// zero when its last packet leaves, the attraction when the buffer empties, so rounding
    /// never leaves a phantom vector, and a message's sums depend on its packets alone).
    total: Slot,
    /// The slot this step's packets go into (the oldest: its packets leave).
    next_slot: usize,
    kept: Vec<Kept>,
    /// Whether the attraction and message vectors are summed (a machine none of whose
    /// behaviours reads them leaves them at zero and keeps only the counts).
    vectors: bool,
}

impl Perceiver {
    /// A fresh model for robot `own_id` running a controller of `method`.
    pub fn new(method: Method, own_id: u8) -> Perceiver {
        Perceiver {
            own_id,
            messages: usize::from(method.max_message()),
            sensor_axes: PROXIMITY_ANGLES_RAD.map(|a| Vec2::polar(1.0, f64::from(a))),
            message_of_byte: message_of_byte(method),
            ground: [(0, 0); GROUND_WINDOW],
            ground_next: 0,
            ground_black: 0,
            ground_white: 0,
            slots: [Slot::default(); BUFFER_STEPS],
            total: Slot::default(),
            next_slot: 0,
            kept: Vec::with_capacity(32),
            vectors: true,
        }
    }

    /// The same model for a controller that reads only the counts of neighbours and messages:
    /// the attraction and message vectors stay zero, and no packet's vector is computed.
    pub fn counts_only(self) -> Perceiver {
        Perceiver { vectors: false, ..self }
    }

    /// Ingests one step's readings and returns what the modules perceive.
    pub fn perceive(&mut self, readings: &Readings) -> Perception {
        let mut p = Perception::default();
        self.perceive_into(readings, Sensing::ALL, &mut p);
        p
    }

    /// As [`perceive`](Self::perceive), writing into `out`, for a step that reads only what
    /// `needs` says: the vectors of sensors it does not read are left as they were. The floor's
    /// and the packets' histories advance whenever they are read, so `needs` must name them
    /// every step if any step reads them (as [`Executor::needs`](crate::Executor::needs) does).
    #[inline(always)]
    pub fn perceive_into(&mut self, readings: &Readings, needs: Sensing, out: &mut Perception) {
        if needs.light {
            // One pass for both sums where both are read (every behaviour that reads the light
            // reads the proximity too): cheaper than two.
            let mut proximity = Vec2::ZERO;
            let mut light = Vec2::ZERO;
            for (i, &axis) in self.sensor_axes.iter().enumerate() {
                proximity += f64::from(readings.proximity[i]) * axis;
                light += f64::from(readings.light[i]) * axis;
            }
            out.proximity = capped(proximity);
            // polar(light₇, angle(Σ)); the angle of the zero vector is 0.
            let sum_length = light.length();
            let direction = if sum_length > 0.0 { (1.0 / sum_length) * light } else { Vec2 { x: 1.0, y: 0.0 } };
            out.light = f64::from(readings.light[7]) * direction;
        } else if needs.proximity {
            let mut proximity = Vec2::ZERO;
            for (&value, &axis) in readings.proximity.iter().zip(&self.sensor_axes) {
                proximity += f64::from(value) * axis;
            }
            out.proximity = capped(proximity);
        }
        if needs.ground {
            out.ground = self.filter_ground(readings.ground);
        }
        if needs.packets {
            out.neighbours = self.ingest_packets(readings);
            out.attraction = self.total.attraction;
            out.messages[..self.messages].copy_from_slice(&self.total.messages[..self.messages]);
        }
    }

    fn filter_ground(&mut self, ground: [f32; 3]) -> f64 {
        // Counts per reading, and running totals over the window (the oldest reading leaves as
        // the newest enters).
        let black = ground.iter().filter(|&&v| v < 0.03).count() as u8;
        let white = ground.iter().filter(|&&v| v > 0.85).count() as u8;
        let (old_black, old_white) = self.ground[self.ground_next];
        self.ground[self.ground_next] = (black, white);
        self.ground_next = (self.ground_next + 1) % GROUND_WINDOW;
        self.ground_black = self.ground_black + black - old_black;
        self.ground_white = self.ground_white + white - old_white;
        if self.ground_black > 10 {
            0.0
        } else if self.ground_white > 10 {
            1.0
        } else {
            0.5
        }
    }

    /// Keeps one packet per sender, writes this step's slot of the buffer, returns n.
    #[inline(always)]
    fn ingest_packets(&mut self, readings: &Readings) -> u32 {
        self.kept.clear();
        for p in &readings.packets {
            let sender = p.sender_id();
            if sender == self.own_id {
                continue;
            }
            let packet = Kept {
                sender,
                range_cm: f64::from(p.range_cm),
                bearing_rad: f64::from(p.bearing_rad),
                message: self.message_of_byte[usize::from(p.message())],
            };
            if let Some(k) = self.kept.iter_mut().find(|k| k.sender == sender) {
                *k = packet;
            } else if p.bearing_rad != 0.0 {
                self.kept.push(packet);
            }
        }
        // Overwriting the oldest slot drops the packets of 11 steps ago.
        let index = self.next_slot;
        self.next_slot = if index + 1 == BUFFER_STEPS { 0 } else { index + 1 };
        let messages = self.messages;
        let slot = &mut self.slots[index];
        if slot.packets > 0 {
            self.total.remove(slot, messages);
            slot.clear(messages);
        }
        for k in &self.kept {
            let contribution = if self.vectors && k.range_cm > 0.0 {
                Vec2::polar(1.0 / (1.0 + k.range_cm), k.bearing_rad)
            } else {
                Vec2::ZERO
            };
            slot.packets += 1;
            slot.attraction += contribution;
            if k.message > 0 {
                let m = &mut slot.messages[usize::from(k.message) - 1];
                m.count += 1;
                m.vector += contribution;
            }
        }
        if slot.packets > 0 {
            self.total.add(slot, messages);
        }
        if self.total.packets == 0 {
            self.total.clear(messages);
        }
        self.kept.len() as u32
    }
}

/// The proximity sum with its length capped at 1.
fn capped(proximity: Vec2) -> Vec2 {
    let length = proximity.length();
    if length > 1.0 { (1.0 / length) * proximity } else { proximity }
}

/// Payload byte → message id h of `method` (0 = none), as [`Method::message_id`] maps them, from
/// the method's few messages rather than a search per byte (a run builds one per robot).
fn message_of_byte(method: Method) -> [u8; 256] {
    let mut table = [0u8; 256];
    // Backwards, so that where two ids shared a byte the lower would win, as the search finds it.
    for h in (0..=method.max_message()).rev() {
        if let Some(byte) = method.message_byte(h) {
            table[usize::from(byte)] = h;
        }
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_message_table_maps_every_byte_as_the_method_does() {
        for method in Method::ALL {
            let table = message_of_byte(method);
            for byte in 0..=255u8 {
                assert_eq!(table[usize::from(byte)], method.message_id(byte).unwrap_or(0), "{method}, byte {byte}");
            }
        }
    }
}
