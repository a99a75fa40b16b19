//! `closed-loop.ssp`: the controller ↔ plant system as System Structure and
//! Parameterization 1.0 (DESIGN §7): `SystemStructure.ssd` with both FMUs as
//! components (`resources/<id>.fmu`), every input and output as a connector, every
//! by-name connection, and a default experiment of the fleet's duration with the
//! OSP annotation libcosim reads for its fixed-step algorithm (base step = the
//! fleet's step).

use crate::fmu::Models;
use crate::zip::Entry;
use comanip_fmu::model::{esc, Causality, Ty};
use comanip_fmu::Kind;
use std::fmt::Write as _;

/// The `SystemStructure.ssd` of the closed loop of `m`.
pub fn ssd(m: &Models, date: &str) -> String {
    let mut x = String::new();
    let _ = writeln!(
        x,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <ssd:SystemStructureDescription \
         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
         xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\" \
         name=\"{name}\" version=\"1.0\" generationTool=\"comanip xtask {v}\" \
         generationDateAndTime=\"{date}\">\n  \
         <ssd:System name=\"closed-loop\" description=\"comanip controller and plant of fleet \
         {name}, connected by name\">\n    <ssd:Elements>",
        name = esc(&m.fleet.name),
        v = env!("CARGO_PKG_VERSION"),
        date = esc(date),
    );
    let models = m
        .models
        .iter()
        .filter(|x| crate::fmu_doc::in_system(x.0, true));
    for (kind, table, _) in models {
        let id = kind.identifier();
        let _ = writeln!(
            x,
            "      <ssd:Component name=\"{id}\" type=\"application/x-fmu-sharedlibrary\" \
             source=\"resources/{id}.fmu\">\n        <ssd:Connectors>"
        );
        for v in table.iter().filter(|v| v.causality != Causality::Parameter) {
            let kind = match v.causality {
                Causality::Input => "input",
                _ => "output",
            };
            let ty = match v.ty {
                Ty::Real => "Real",
                Ty::Integer => "Integer",
            };
            let _ = writeln!(
                x,
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:{ty}/></ssd:Connector>",
                esc(&v.name)
            );
        }
        let _ = writeln!(x, "        </ssd:Connectors>\n      </ssd:Component>");
    }
    let _ = writeln!(x, "    </ssd:Elements>\n    <ssd:Connections>");
    for c in crate::fmu_doc::connections(m, true) {
        let _ = writeln!(
            x,
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" \
             endElement=\"{}\" endConnector=\"{}\"/>",
            c.from.identifier(),
            esc(&c.out),
            c.to.identifier(),
            esc(&c.input)
        );
    }
    let _ = writeln!(
        x,
        "    </ssd:Connections>\n  </ssd:System>\n  \
         <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{stop:?}\">\n    <ssd:Annotations>\n      \
         <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm>\
         <osp:FixedStepAlgorithm baseStepSize=\"{step:?}\"/></osp:Algorithm>\n      \
         </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>\n\
         </ssd:SystemStructureDescription>",
        stop = m.fleet.duration(),
        step = m.fleet.step(),
    );
    x
}

/// The `.ssp` archive: `SystemStructure.ssd` and the FMUs (stored: they are
/// compressed already) as `resources/<id>.fmu`.
pub fn ssp(m: &Models, fmus: &[(Kind, Vec<u8>)], epoch: i64) -> Result<Vec<u8>, String> {
    let mut entries = vec![Entry::deflated(
        "SystemStructure.ssd",
        ssd(m, &crate::stamp::iso8601(epoch)),
    )];
    for (kind, bytes) in fmus.iter().filter(|x| crate::fmu_doc::in_system(x.0, true)) {
        entries.push(Entry {
            name: format!("resources/{}.fmu", kind.identifier()),
            data: bytes.clone(),
            stored: true,
        });
    }
    crate::zip::zip(&entries, epoch)
}
