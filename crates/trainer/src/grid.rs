//! Task grids: the cells a trainer chooses among, as data (a TOML file or one of two built-in grids).
//!
//! A kick task has four parameters: the desired distance (m) and direction (degrees, 0 straight ahead of the
//! robot, positive to its left), and the robot's position relative to the ball (m, in the ball's frame: x
//! towards the target direction's zero, y to the left). A grid varies two of them over a list of values each;
//! the other two keep the grid's fixed values. Cells are numbered row-major: `cell = i0 * len1 + i1`.

use serde::{Deserialize, Serialize};

/// One task parameter a grid can vary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Param {
    /// Desired kick distance in metres.
    Distance,
    /// Desired kick direction in degrees (positive to the robot's left).
    Direction,
    /// The robot's x relative to the ball in metres.
    RelX,
    /// The robot's y relative to the ball in metres.
    RelY,
}

/// One episode's task: every parameter, and the grid cell it came from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Task {
    /// The cell index in its grid (row-major over the two axes).
    pub cell: usize,
    /// Desired distance (m).
    pub distance: f64,
    /// Desired direction (degrees, positive to the robot's left).
    pub direction_deg: f64,
    /// The robot's x relative to the ball (m).
    pub rel_x: f64,
    /// The robot's y relative to the ball (m).
    pub rel_y: f64,
}

/// One axis of a grid: the parameter it varies and its values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Which parameter.
    pub param: Param,
    /// Its values, in order.
    pub values: Vec<f64>,
}

/// The values of all four parameters that the grid's axes do not vary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fixed {
    /// Desired distance (m).
    pub distance: f64,
    /// Desired direction (degrees).
    pub direction_deg: f64,
    /// The robot's x relative to the ball (m).
    pub rel_x: f64,
    /// The robot's y relative to the ball (m).
    pub rel_y: f64,
}

/// A two-axis task grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskGrid {
    /// A short name (`distance-direction`, `relative-position`, or a file's own).
    pub name: String,
    /// The first axis (rows).
    pub rows: Axis,
    /// The second axis (columns).
    pub columns: Axis,
    /// The parameters no axis varies.
    pub fixed: Fixed,
}

/// A grid description that cannot be used.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GridError {
    /// The TOML text does not parse or lacks a field.
    #[error("task grid: {0}")]
    Toml(String),
    /// An axis has no values, or a value is not finite.
    #[error("task grid axis {0:?} needs at least one finite value")]
    BadAxis(Param),
    /// Both axes vary the same parameter.
    #[error("task grid axes both vary {0:?}")]
    SameParam(Param),
    /// A distance is not positive (the reward divides by it).
    #[error("task grid distance {0} must be positive")]
    BadDistance(f64),
    /// No built-in grid has this name.
    #[error(
        "no built-in task grid named {0:?} (use distance-direction or relative-position, or a TOML file)"
    )]
    UnknownName(String),
}

/// Where the robot stands relative to the ball by default: 0.18 m behind it and 0.05 m to its left, so the
/// right foot is behind the ball (our choice; the paper does not say).
pub const DEFAULT_REL: (f64, f64) = (-0.18, 0.05);

impl TaskGrid {
    /// The paper's distance x direction subdomain, our reading of it: 18 directions from -85 to 85 degrees in
    /// steps of 10 and 14 distances of 2 to 15 m, the robot at [`DEFAULT_REL`].
    pub fn distance_direction() -> TaskGrid {
        TaskGrid {
            name: "distance-direction".into(),
            rows: Axis {
                param: Param::Direction,
                values: (0..18).map(|i| -85.0 + 10.0 * i as f64).collect(),
            },
            columns: Axis {
                param: Param::Distance,
                values: (2..=15).map(f64::from).collect(),
            },
            fixed: Fixed {
                distance: 8.0,
                direction_deg: 0.0,
                rel_x: DEFAULT_REL.0,
                rel_y: DEFAULT_REL.1,
            },
        }
    }

    /// The relative x x y subdomain, our choice: the robot 0.10-0.30 m behind the ball (5 values) and 0.15 m
    /// to its right to 0.15 m to its left (7 values), for a kick of 6 m straight ahead.
    pub fn relative_position() -> TaskGrid {
        TaskGrid {
            name: "relative-position".into(),
            rows: Axis {
                param: Param::RelX,
                values: (0..5).map(|i| -0.30 + 0.05 * i as f64).collect(),
            },
            columns: Axis {
                param: Param::RelY,
                values: (0..7).map(|i| -0.15 + 0.05 * i as f64).collect(),
            },
            fixed: Fixed {
                distance: 6.0,
                direction_deg: 0.0,
                rel_x: DEFAULT_REL.0,
                rel_y: DEFAULT_REL.1,
            },
        }
    }

    /// A built-in grid by name.
    pub fn builtin(name: &str) -> Result<TaskGrid, GridError> {
        match name {
            "distance-direction" => Ok(Self::distance_direction()),
            "relative-position" => Ok(Self::relative_position()),
            other => Err(GridError::UnknownName(other.into())),
        }
    }

    /// A grid from TOML (the fields of [`TaskGrid`]), validated.
    pub fn from_toml_str(text: &str) -> Result<TaskGrid, GridError> {
        let grid: TaskGrid = toml::from_str(text).map_err(|e| GridError::Toml(e.to_string()))?;
        grid.validate()?;
        Ok(grid)
    }

    /// The grid as TOML, readable by [`TaskGrid::from_toml_str`].
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a task grid always serialises")
    }

    /// Checks that the grid can be used.
    pub fn validate(&self) -> Result<(), GridError> {
        for axis in [&self.rows, &self.columns] {
            if axis.values.is_empty() || axis.values.iter().any(|v| !v.is_finite()) {
                return Err(GridError::BadAxis(axis.param));
            }
        }
        if self.rows.param == self.columns.param {
            return Err(GridError::SameParam(self.rows.param));
        }
        for cell in 0..self.cells() {
            let d = self.task(cell).distance;
            if !(d.is_finite() && d > 0.0) {
                return Err(GridError::BadDistance(d));
            }
        }
        Ok(())
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.rows.values.len() * self.columns.values.len()
    }

    /// The (row, column) of a cell.
    pub fn coordinates(&self, cell: usize) -> (usize, usize) {
        (
            cell / self.columns.values.len(),
            cell % self.columns.values.len(),
        )
    }

    /// The task of cell `cell` (`cell < self.cells()`).
    pub fn task(&self, cell: usize) -> Task {
        assert!(
            cell < self.cells(),
            "cell {cell} outside a grid of {}",
            self.cells()
        );
        let (row, column) = self.coordinates(cell);
        let mut task = Task {
            cell,
            distance: self.fixed.distance,
            direction_deg: self.fixed.direction_deg,
            rel_x: self.fixed.rel_x,
            rel_y: self.fixed.rel_y,
        };
        for (axis, index) in [(&self.rows, row), (&self.columns, column)] {
            let value = axis.values[index];
            match axis.param {
                Param::Distance => task.distance = value,
                Param::Direction => task.direction_deg = value,
                Param::RelX => task.rel_x = value,
                Param::RelY => task.rel_y = value,
            }
        }
        task
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_grid_has_18_directions_by_14_distances() {
        let grid = TaskGrid::distance_direction();
        assert_eq!(grid.cells(), 252);
        let first = grid.task(0);
        assert_eq!((first.direction_deg, first.distance), (-85.0, 2.0));
        let last = grid.task(251);
        assert_eq!((last.direction_deg, last.distance), (85.0, 15.0));
        assert_eq!(grid.task(14).direction_deg, -75.0);
        assert_eq!(grid.task(14).distance, 2.0);
    }

    #[test]
    fn a_grid_round_trips_through_toml() {
        for grid in [
            TaskGrid::distance_direction(),
            TaskGrid::relative_position(),
        ] {
            let back = TaskGrid::from_toml_str(&grid.to_toml_string()).unwrap();
            assert_eq!(back, grid);
        }
    }

    #[test]
    fn bad_grids_are_errors() {
        let mut grid = TaskGrid::distance_direction();
        grid.columns.values.clear();
        assert_eq!(grid.validate(), Err(GridError::BadAxis(Param::Distance)));
        let mut grid = TaskGrid::distance_direction();
        grid.columns.values[0] = 0.0;
        assert_eq!(grid.validate(), Err(GridError::BadDistance(0.0)));
        let mut grid = TaskGrid::relative_position();
        grid.columns.param = Param::RelX;
        assert_eq!(grid.validate(), Err(GridError::SameParam(Param::RelX)));
        assert!(matches!(
            TaskGrid::from_toml_str("name = 3"),
            Err(GridError::Toml(_))
        ));
        assert!(TaskGrid::builtin("nope").is_err());
    }
}
