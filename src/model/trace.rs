//! The one layout of a run's per-step trace, as `simulate --csv`, `run --csv`, `demo` and `plot`
//! read and write it: six train columns, then three a car.

/// The train's columns, in order.
pub const TRAIN: [&str; 6] = [
    "t_s",
    "v_kmh",
    "x_m",
    "a_ref_mps2",
    "a_mps2",
    "a_total_mps2",
];

/// The index of each of [`TRAIN`]'s columns.
pub mod col {
    pub const T: usize = 0;
    pub const V: usize = 1;
    pub const X: usize = 2;
    pub const A_REF: usize = 3;
    pub const A: usize = 4;
    pub const A_TOTAL: usize = 5;
}

/// What each car has, in order: electric and pneumatic force, kN, and cylinder pressure, kPa.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CarColumn {
    Feb = 0,
    Fab = 1,
    Pbc = 2,
}

const PER_CAR: usize = 3;

/// The column of `what` for car `car` (0-based).
pub fn car_column(car: usize, what: CarColumn) -> usize {
    TRAIN.len() + PER_CAR * car + what as usize
}

/// The number of cars a header of `n` columns has, if it is one of this layout's widths.
pub fn cars_of(n: usize) -> Option<usize> {
    let cars = n.checked_sub(TRAIN.len())? / PER_CAR;
    (cars >= 1 && n == TRAIN.len() + PER_CAR * cars).then_some(cars)
}

/// The header for `cars` cars.
pub fn columns(cars: usize) -> Vec<String> {
    let mut h: Vec<String> = TRAIN.iter().map(|s| s.to_string()).collect();
    for n in 1..=cars {
        h.push(format!("car{n}_feb_kn"));
        h.push(format!("car{n}_fab_kn"));
        h.push(format!("car{n}_pbc_kpa"));
    }
    h
}

/// The columns a run with adhesion adds after [`columns`]: each car's slide (0/1) and the
/// adhesion it uses (its force over its braked weight).
pub fn adhesion_columns(cars: usize) -> Vec<String> {
    (1..=cars)
        .flat_map(|n| [format!("car{n}_slide"), format!("car{n}_mu_used")])
        .collect()
}

/// Fills `row` with the train's values, then each car's (FEB kN, FAB kN, pBC kPa).
pub fn write_row(row: &mut Vec<f64>, train: [f64; 6], cars: impl Iterator<Item = [f64; 3]>) {
    row.clear();
    row.extend(train);
    for c in cars {
        row.extend(c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_columns_and_their_indices_agree() {
        let h = columns(5);
        assert_eq!(h.len(), 21);
        assert_eq!(h[car_column(0, CarColumn::Feb)], "car1_feb_kn");
        assert_eq!(h[car_column(4, CarColumn::Pbc)], "car5_pbc_kpa");
        assert_eq!(cars_of(h.len()), Some(5));
        assert_eq!(cars_of(8), None);
        assert_eq!(cars_of(6), None);
    }
}
