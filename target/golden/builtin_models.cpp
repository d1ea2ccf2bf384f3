// Generated from common/models/*.yaml (lengths to nm, angles to bam, as host::to_fixed does);
// test_golden_models keeps it honest.
#include "builtin_models.hpp"

namespace rrr::golden {

const std::array<NamedModel, 5> kBuiltinModels = {{
    NamedModel{"theoretical", core::ModelFx{{{
        core::ChainFx{245000000, 242000000, 112000000, 400000000, core::Bam32(2505397589u), core::Bam32(2505397589u), core::Bam32(0u), 1},
        core::ChainFx{245000000, 242000000, 112000000, 400000000, core::Bam32(3937053355u), core::Bam32(3937053355u), core::Bam32(0u), 1},
        core::ChainFx{245000000, 242000000, 112000000, 400000000, core::Bam32(1073741824u), core::Bam32(1073741824u), core::Bam32(0u), 1}}}}},
    NamedModel{"modified-1", core::ModelFx{{{
        core::ChainFx{243000000, 242000000, 110000000, 400000000, core::Bam32(2505397589u), core::Bam32(2505397589u), core::Bam32(0u), 1},
        core::ChainFx{245000000, 241000000, 110000000, 400000000, core::Bam32(3937053355u), core::Bam32(3937053355u), core::Bam32(0u), 1},
        core::ChainFx{245000000, 241000000, 110000000, 400000000, core::Bam32(1073741824u), core::Bam32(1073741824u), core::Bam32(0u), 1}}}}},
    NamedModel{"modified-2", core::ModelFx{{{
        core::ChainFx{243000000, 241000000, 110000000, 400000000, core::Bam32(2505397589u), core::Bam32(2505397589u), core::Bam32(0u), 1},
        core::ChainFx{244000000, 241000000, 110000000, 400000000, core::Bam32(3937053355u), core::Bam32(3937053355u), core::Bam32(0u), 1},
        core::ChainFx{243000000, 240000000, 110000000, 400000000, core::Bam32(1073741824u), core::Bam32(1073741824u), core::Bam32(0u), 1}}}}},
    NamedModel{"modified-3", core::ModelFx{{{
        core::ChainFx{243000000, 241000000, 110000000, 400000000, core::Bam32(2505397589u), core::Bam32(2505397589u), core::Bam32(0u), 1},
        core::ChainFx{244000000, 241000000, 110000000, 400000000, core::Bam32(3937053355u), core::Bam32(3937053355u), core::Bam32(0u), 1},
        core::ChainFx{243000000, 240000000, 110000000, 400000000, core::Bam32(1073741824u), core::Bam32(1073741824u), core::Bam32(0u), 1}}}}},
    NamedModel{"modified-4", core::ModelFx{{{
        core::ChainFx{244000000, 241000000, 110000000, 399000000, core::Bam32(2505397589u), core::Bam32(2505397589u), core::Bam32(0u), 1},
        core::ChainFx{244000000, 241000000, 110000000, 400000000, core::Bam32(3937053355u), core::Bam32(3937053355u), core::Bam32(0u), 1},
        core::ChainFx{243000000, 240000000, 110000000, 400000000, core::Bam32(1073741824u), core::Bam32(1073741824u), core::Bam32(0u), 1}}}}},
}};

}  // namespace rrr::golden
