//! The wheel: parametric cross-section (thesis 3.5.2.1), axisymmetric modal analysis and
//! modal identification (3.5.2.2, 3.6), and the modal receptance (2.3.2, Eq. 2.6).

pub mod fatigue;
pub mod modal;
pub mod receptance;
pub mod section;

pub use modal::{ModalOptions, ModalSolution, Mode, ModeClass, WheelModel};
pub use section::{SectionLandmarks, WheelError, WheelGenes, WheelSection, WheelTemplate};
